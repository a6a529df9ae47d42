// SPDX-License-Identifier: LGPL-3.0-or-later
#include <IexBaseExc.h>
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <png.h>
#include <rendergirl/error.h>
#include <rendergirl/image_io.h>
#include <rendergirl/limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <random>

namespace rg {
namespace {

size_t PixelCount(const Frame& frame) {
  return static_cast<size_t>(frame.width) * frame.height;
}

/// Rejects frames whose buffers do not match their size before any file is created.
void CheckFrame(const std::string& path, const Frame& frame) {
  if (frame.width == 0 || frame.height == 0)
    throw Error(fmt::format("cannot write '{}': the frame is empty ({}x{})", path, frame.width, frame.height));
  const size_t n = PixelCount(frame);
  auto check = [&](size_t actual, size_t perPixel, const char* what) {
    if (actual != n * perPixel)
      throw Error(fmt::format("cannot write '{}': the frame's {} buffer has {} values, {}x{} needs {}", path, what,
                              actual, frame.width, frame.height, n * perPixel));
  };
  check(frame.rgba.size(), 4, "rgba");
  if (!frame.depth.empty()) check(frame.depth.size(), 1, "depth");
  if (!frame.normal.empty()) check(frame.normal.size(), 3, "normal");
  if (!frame.object.empty()) check(frame.object.size(), 1, "object");
  if (!frame.triangle.empty()) check(frame.triangle.size(), 1, "triangle");
}

uint8_t ToByte(float encoded) {
  return static_cast<uint8_t>(std::lround(std::clamp(encoded, 0.0f, 1.0f) * 255.0f));
}

float Clamp01(float v) {
  // NaN compares false everywhere, so it lands on 0 rather than propagating.
  return v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;
}

// libpng reports errors by longjmp. Everything that owns memory lives outside
// the functions that call setjmp, and those functions only make libpng calls,
// so a longjmp never skips a C++ destructor.
struct PngContext {
  char message[256] = "unknown libpng error";
};

void PngError(png_structp png, png_const_charp message) {
  auto* context = static_cast<PngContext*>(png_get_error_ptr(png));
  std::snprintf(context->message, sizeof context->message, "%s", message ? message : "libpng error");
  png_longjmp(png, 1);
}

void PngWarning(png_structp, png_const_charp) {}

bool PngWriteAll(png_structp png, png_infop info, FILE* file, png_uint_32 width, png_uint_32 height, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, file);
  png_set_IHDR(png, info, width, height, 8, PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  return true;
}

/// Reads the header and sets up conversion to 8-bit RGBA.
bool PngReadHeader(png_structp png, png_infop info, FILE* file, png_uint_32* width, png_uint_32* height,
                   size_t* rowBytes) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, file);
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  const png_byte colorType = png_get_color_type(png, info);
  png_set_expand(png);
  png_set_strip_16(png);
  if (colorType == PNG_COLOR_TYPE_GRAY || colorType == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
  if (!(colorType & PNG_COLOR_MASK_ALPHA) && !png_get_valid(png, info, PNG_INFO_tRNS))
    png_set_filler(png, 0xFF, PNG_FILLER_AFTER);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  *width = png_get_image_width(png, info);
  *height = png_get_image_height(png, info);
  *rowBytes = png_get_rowbytes(png, info);
  return true;
}

bool PngReadRows(png_structp png, png_infop info, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_image(png, rows);
  png_read_end(png, info);
  return true;
}

struct FileCloser {
  void operator()(FILE* f) const {
    if (f) std::fclose(f);
  }
};
using FilePtr = std::unique_ptr<FILE, FileCloser>;

namespace fs = std::filesystem;

/// The file a write to `path` replaces: `path` itself, or the end of its chain
/// of symbolic links (which may not exist yet), so the links survive the rename.
fs::path ResolveTarget(const std::string& path) {
  fs::path p = path;
  for (int hops = 0;; ++hops) {
    std::error_code ec;
    if (!fs::is_symlink(fs::symlink_status(p, ec))) return p;
    if (hops == 40) throw Error(fmt::format("cannot write '{}': too many levels of symbolic links", path));
    fs::path link = fs::read_symlink(p, ec);
    if (ec) throw Error(fmt::format("cannot write '{}': {}", path, ec.message()));
    p = link.is_absolute() ? link : p.parent_path() / link;
  }
}

fs::path DirectoryOf(const fs::path& file) {
  return file.has_parent_path() ? file.parent_path() : fs::path(".");
}

/// Where a write to `path` lands.
struct WriteTarget {
  fs::path file;         ///< the regular file replaced (the end of a symlink chain), or the device written
  bool inPlace = false;  ///< a device or FIFO (/dev/null, /dev/stdout): written straight into, nothing replaced
};

WriteTarget Locate(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw Error(fmt::format("cannot write '{}': it is a directory", path));
    if (!S_ISREG(st.st_mode)) return {path, true};
    // The rename would replace a read-only file too; refuse, as opening it for writing does.
    if (::access(path.c_str(), W_OK) != 0)
      throw Error(fmt::format("cannot create '{}': {}", path, std::strerror(errno)));
  }
  return {ResolveTarget(path), false};
}

/// Creates a new, empty file beside `target` with a name no other writer uses
/// (O_EXCL), mode 0666 less the umask as fopen would give. Returns -1 with errno set.
int CreateSibling(const fs::path& target, std::string* created) {
  static std::atomic<uint64_t> counter{0};
  static thread_local std::mt19937_64 random{std::random_device{}()};
  for (int attempt = 0; attempt < 100; ++attempt) {
    // The target's name, shortened so the temporary's stays under NAME_MAX.
    const fs::path candidate =
        DirectoryOf(target) / fmt::format(".{}.tmp-{}-{}-{:x}", target.filename().string().substr(0, 180), getpid(),
                                          counter++, random() & 0xFFFFFF);
    const int fd = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      *created = candidate.string();
      return fd;
    }
    if (errno != EEXIST) return -1;
  }
  errno = EEXIST;
  return -1;
}

/// A write that replaces `path` whole or not at all: the bytes go to a
/// temporary file in the target's directory, which Commit() flushes to the
/// disk and renames over the target. Until then the old file is untouched,
/// and the temporary is removed on any failure (the destructor). A device or
/// FIFO is written in place: there is no file to replace.
class AtomicFile {
 public:
  explicit AtomicFile(const std::string& path) : m_path(path) {
    const WriteTarget target = Locate(path);
    m_target = target.file;
    m_inPlace = target.inPlace;
    if (m_inPlace) {
      m_file = std::fopen(path.c_str(), "wb");
      if (!m_file) throw Error(fmt::format("cannot create '{}': {}", path, std::strerror(errno)));
      return;
    }
    const int fd = CreateSibling(m_target, &m_temp);
    if (fd < 0) throw Error(fmt::format("cannot create '{}': {}", path, std::strerror(errno)));
    m_file = ::fdopen(fd, "wb");
    if (!m_file) {
      const int err = errno;
      ::close(fd);
      Discard();
      throw Error(fmt::format("cannot create '{}': {}", path, std::strerror(err)));
    }
    // A replaced file keeps its permission bits; a new one gets fopen's.
    struct stat old {};
    if (::stat(m_target.c_str(), &old) == 0) (void)::fchmod(fd, old.st_mode & 07777);
  }
  ~AtomicFile() {
    if (m_file) std::fclose(m_file);
    if (!m_temp.empty()) Discard();
  }
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  FILE* Get() const { return m_file; }

  /// Flushes, syncs and closes the temporary, then renames it over the target.
  void Commit() {
    // Buffered data reaches the disk only here, so a full disk shows up now.
    const bool written = std::fflush(m_file) == 0 && (m_inPlace || ::fsync(fileno(m_file)) == 0);
    int err = errno;
    const bool closed = std::fclose(m_file) == 0;
    if (written && !closed) err = errno;
    m_file = nullptr;
    if (!written || !closed) throw Error(fmt::format("cannot write '{}': {}", m_path, std::strerror(err)));
    if (m_inPlace) return;
    if (std::rename(m_temp.c_str(), m_target.c_str()) != 0)
      throw Error(fmt::format("cannot write '{}': {}", m_path, std::strerror(errno)));
    m_temp.clear();
    // The rename itself is durable once the directory is synced; some file
    // systems cannot sync a directory, and the image is whole either way.
    const int dir = ::open(DirectoryOf(m_target).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dir >= 0) {
      (void)::fsync(dir);
      ::close(dir);
    }
  }

 private:
  void Discard() {
    ::unlink(m_temp.c_str());
    m_temp.clear();
  }

  std::string m_path;
  fs::path m_target;
  std::string m_temp;
  FILE* m_file = nullptr;
  bool m_inPlace = false;
};

/// OpenEXR's output through our FILE*. OpenEXR swallows errors while it
/// finishes a file in ~OutputFile, so a failure is also kept here to check after.
class ExrStream final : public Imf::OStream {
 public:
  ExrStream(FILE* file, const std::string& name) : Imf::OStream(name.c_str()), m_file(file) {}
  void write(const char c[], int n) override {
    if (std::fwrite(c, 1, static_cast<size_t>(n), m_file) != static_cast<size_t>(n)) Fail();
  }
  uint64_t tellp() override {
    const off_t at = ::ftello(m_file);
    if (at < 0) Fail();
    return static_cast<uint64_t>(at);
  }
  void seekp(uint64_t pos) override {
    if (::fseeko(m_file, static_cast<off_t>(pos), SEEK_SET) != 0) Fail();
  }
  /// The first failure's message; empty when every call succeeded.
  const std::string& Failure() const { return m_failure; }

 private:
  [[noreturn]] void Fail() {
    if (m_failure.empty()) m_failure = std::strerror(errno ? errno : EIO);
    throw IEX_NAMESPACE::IoExc(m_failure);
  }

  FILE* m_file;
  std::string m_failure;
};

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

/// ".png" or ".exr", lower-cased; throws naming the path otherwise.
std::string ImageExtension(const std::string& path) {
  const fs::path file = fs::path(path).filename();
  const std::string ext = Lower(file.extension().string());
  if (ext == ".png" || ext == ".exr") return ext;
  // "dir/.png" is a hidden file without an extension, not a PNG without a name.
  const std::string name = Lower(file.string());
  if (name == ".png" || name == ".exr")
    throw Error(fmt::format("cannot write '{}': '{}' is an extension without a file name", path, file.string()));
  throw Error(fmt::format("cannot write '{}': unknown image extension '{}' (expected .png or .exr)", path,
                          ext.empty() ? std::string("none") : ext));
}

}  // namespace

float LinearToSrgb(float v) {
  v = Clamp01(v);
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

float SrgbToLinear(float v) {
  v = Clamp01(v);
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

void CheckOutputFile(const std::string& path) {
  if (path.empty()) throw Error("cannot write '': the output path is empty");
  const WriteTarget located = Locate(path);
  if (located.inPlace) {
    if (::access(path.c_str(), W_OK) != 0)
      throw Error(fmt::format("cannot write '{}': {}", path, std::strerror(errno)));
    return;
  }
  const fs::path& target = located.file;
  std::error_code ec;
  const fs::path dir = DirectoryOf(target);
  const fs::file_status st = fs::status(dir, ec);
  if (!fs::exists(st)) throw Error(fmt::format("cannot write '{}': directory '{}' does not exist", path, dir.string()));
  if (!fs::is_directory(st)) throw Error(fmt::format("cannot write '{}': '{}' is not a directory", path, dir.string()));
  // Permission bits say nothing to root or on a read-only mount: create the
  // kind of file the write will create, and remove it.
  std::string probe;
  const int fd = CreateSibling(target, &probe);
  if (fd < 0)
    throw Error(fmt::format("cannot write '{}': directory '{}' is not writable ({})", path, dir.string(),
                            std::strerror(errno)));
  ::close(fd);
  ::unlink(probe.c_str());
}

void CheckImageOutput(const std::string& path) {
  // A directory first: "out.png/" or a folder named like an image says more than its extension would.
  std::error_code ec;
  if (!path.empty() && fs::is_directory(path, ec))
    throw Error(fmt::format("cannot write '{}': it is a directory", path));
  ImageExtension(path);
  CheckOutputFile(path);
}

void WriteImage(const std::string& path, const Frame& frame) {
  if (ImageExtension(path) == ".png") return WritePng(path, frame);
  return WriteExr(path, frame);
}

void WritePng(const std::string& path, const Frame& frame) {
  CheckFrame(path, frame);
  const size_t rowBytes = static_cast<size_t>(frame.width) * 4;
  std::vector<png_byte> pixels(rowBytes * frame.height);
  for (size_t i = 0; i < PixelCount(frame); ++i) {
    for (int c = 0; c < 3; ++c) pixels[4 * i + c] = ToByte(LinearToSrgb(frame.rgba[4 * i + c]));
    pixels[4 * i + 3] = ToByte(Clamp01(frame.rgba[4 * i + 3]));
  }
  std::vector<png_bytep> rows(frame.height);
  for (uint32_t y = 0; y < frame.height; ++y) rows[y] = pixels.data() + y * rowBytes;

  AtomicFile file(path);
  PngContext context;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &context, PngError, PngWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    throw Error(fmt::format("cannot write '{}': libpng could not allocate its state", path));
  }
  const bool ok = PngWriteAll(png, info, file.Get(), frame.width, frame.height, rows.data());
  png_destroy_write_struct(&png, &info);
  if (!ok) throw Error(fmt::format("cannot write '{}': {}", path, context.message));
  file.Commit();
}

Frame ReadPng(const std::string& path) {
  FilePtr file(std::fopen(path.c_str(), "rb"));
  if (!file) throw Error(fmt::format("cannot open '{}': {}", path, std::strerror(errno)));
  png_byte signature[8] = {};
  if (std::fread(signature, 1, sizeof signature, file.get()) != sizeof signature || png_sig_cmp(signature, 0, 8) != 0)
    throw Error(fmt::format("cannot read '{}': not a PNG file", path));

  PngContext context;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &context, PngError, PngWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  struct Guard {
    png_structp& png;
    png_infop& info;
    ~Guard() { png_destroy_read_struct(&png, &info, nullptr); }
  } guard{png, info};
  if (!png || !info) throw Error(fmt::format("cannot read '{}': libpng could not allocate its state", path));

  png_uint_32 width = 0, height = 0;
  size_t rowBytes = 0;
  if (!PngReadHeader(png, info, file.get(), &width, &height, &rowBytes))
    throw Error(fmt::format("cannot read '{}': {}", path, context.message));
  if (width == 0 || height == 0 || static_cast<uint64_t>(width) * height > kMaxImagePixels ||
      rowBytes != static_cast<size_t>(width) * 4)
    throw Error(fmt::format("cannot read '{}': unsupported PNG layout ({}x{}, {} bytes per row)", path, width, height,
                            rowBytes));

  std::vector<png_byte> pixels(rowBytes * height);
  std::vector<png_bytep> rows(height);
  for (png_uint_32 y = 0; y < height; ++y) rows[y] = pixels.data() + y * rowBytes;
  if (!PngReadRows(png, info, rows.data())) throw Error(fmt::format("cannot read '{}': {}", path, context.message));

  Frame frame;
  frame.width = width;
  frame.height = height;
  frame.rgba.resize(PixelCount(frame) * 4);
  for (size_t i = 0; i < PixelCount(frame); ++i) {
    for (int c = 0; c < 3; ++c) frame.rgba[4 * i + c] = SrgbToLinear(pixels[4 * i + c] / 255.0f);
    frame.rgba[4 * i + 3] = pixels[4 * i + 3] / 255.0f;
  }
  return frame;
}

void WriteExr(const std::string& path, const Frame& frame) {
  CheckFrame(path, frame);
  AtomicFile file(path);
  ExrStream stream(file.Get(), path);
  try {
    const int width = static_cast<int>(frame.width);
    const int height = static_cast<int>(frame.height);
    Imf::Header header(width, height);
    header.compression() = Imf::ZIP_COMPRESSION;
    Imf::FrameBuffer buffer;
    const Imath::Box2i window = header.dataWindow();
    // Slices only read from these pointers when writing.
    auto insert = [&](const char* name, Imf::PixelType type, const void* base, size_t xStride) {
      header.channels().insert(name, Imf::Channel(type));
      buffer.insert(name, Imf::Slice::Make(type, base, window, xStride, xStride * frame.width));
    };
    const float* rgba = frame.rgba.data();
    insert("R", Imf::FLOAT, rgba + 0, 4 * sizeof(float));
    insert("G", Imf::FLOAT, rgba + 1, 4 * sizeof(float));
    insert("B", Imf::FLOAT, rgba + 2, 4 * sizeof(float));
    insert("A", Imf::FLOAT, rgba + 3, 4 * sizeof(float));
    if (!frame.depth.empty()) insert("depth", Imf::FLOAT, frame.depth.data(), sizeof(float));
    if (!frame.normal.empty()) {
      insert("normal.X", Imf::FLOAT, frame.normal.data() + 0, 3 * sizeof(float));
      insert("normal.Y", Imf::FLOAT, frame.normal.data() + 1, 3 * sizeof(float));
      insert("normal.Z", Imf::FLOAT, frame.normal.data() + 2, 3 * sizeof(float));
    }
    if (!frame.object.empty()) insert("object", Imf::UINT, frame.object.data(), sizeof(uint32_t));
    if (!frame.triangle.empty()) insert("triangle", Imf::UINT, frame.triangle.data(), sizeof(uint32_t));

    Imf::OutputFile out(stream, header);
    out.setFrameBuffer(buffer);
    out.writePixels(height);
  } catch (const std::exception& e) {
    throw Error(fmt::format("cannot write '{}': {}", path, stream.Failure().empty() ? e.what() : stream.Failure()));
  }
  // ~OutputFile wrote the offset table, and reports no failure of its own.
  if (!stream.Failure().empty()) throw Error(fmt::format("cannot write '{}': {}", path, stream.Failure()));
  file.Commit();
}

Frame ReadExr(const std::string& path) {
  try {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i window = file.header().dataWindow();
    const int64_t width = static_cast<int64_t>(window.max.x) - window.min.x + 1;
    const int64_t height = static_cast<int64_t>(window.max.y) - window.min.y + 1;
    if (width <= 0 || height <= 0 || static_cast<uint64_t>(width * height) > kMaxImagePixels)
      throw Error(fmt::format("cannot read '{}': unsupported image size {}x{}", path, width, height));

    Frame frame;
    frame.width = static_cast<uint32_t>(width);
    frame.height = static_cast<uint32_t>(height);
    const size_t n = PixelCount(frame);
    const Imf::ChannelList& channels = file.header().channels();
    auto has = [&](const char* name) { return channels.findChannel(name) != nullptr; };

    Imf::FrameBuffer buffer;
    auto insert = [&](const char* name, Imf::PixelType type, void* base, size_t xStride, double fill) {
      buffer.insert(name, Imf::Slice::Make(type, base, window, xStride, xStride * frame.width, 1, 1, fill));
    };
    frame.rgba.resize(n * 4);
    float* rgba = frame.rgba.data();
    // Missing colour channels read as black, a missing alpha as opaque.
    insert("R", Imf::FLOAT, rgba + 0, 4 * sizeof(float), 0.0);
    insert("G", Imf::FLOAT, rgba + 1, 4 * sizeof(float), 0.0);
    insert("B", Imf::FLOAT, rgba + 2, 4 * sizeof(float), 0.0);
    insert("A", Imf::FLOAT, rgba + 3, 4 * sizeof(float), 1.0);
    if (has("depth")) {
      frame.depth.resize(n);
      insert("depth", Imf::FLOAT, frame.depth.data(), sizeof(float), 0.0);
    }
    if (has("normal.X") || has("normal.Y") || has("normal.Z")) {
      frame.normal.resize(n * 3);
      insert("normal.X", Imf::FLOAT, frame.normal.data() + 0, 3 * sizeof(float), 0.0);
      insert("normal.Y", Imf::FLOAT, frame.normal.data() + 1, 3 * sizeof(float), 0.0);
      insert("normal.Z", Imf::FLOAT, frame.normal.data() + 2, 3 * sizeof(float), 0.0);
    }
    if (has("object")) {
      frame.object.resize(n);
      insert("object", Imf::UINT, frame.object.data(), sizeof(uint32_t), 0.0);
    }
    if (has("triangle")) {
      frame.triangle.resize(n);
      insert("triangle", Imf::UINT, frame.triangle.data(), sizeof(uint32_t), 0.0);
    }
    file.setFrameBuffer(buffer);
    file.readPixels(window.min.y, window.max.y);
    return frame;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(fmt::format("cannot read '{}': {}", path, e.what()));
  }
}

}  // namespace rg

// SPDX-License-Identifier: LGPL-3.0-or-later
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <fmt/format.h>
#include <png.h>
#include <rendergirl/error.h>
#include <rendergirl/image_io.h>
#include <rendergirl/settings.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>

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

/// Removes a half-written file unless Keep() is called.
class PartialFile {
 public:
  explicit PartialFile(const std::string& path) : m_path(path) {}
  ~PartialFile() {
    if (!m_keep) {
      std::error_code ignored;
      std::filesystem::remove(m_path, ignored);
    }
  }
  PartialFile(const PartialFile&) = delete;
  PartialFile& operator=(const PartialFile&) = delete;
  void Keep() { m_keep = true; }

 private:
  std::string m_path;
  bool m_keep = false;
};

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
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

void WriteImage(const std::string& path, const Frame& frame) {
  const std::string ext = LowerExtension(path);
  if (ext == ".png") return WritePng(path, frame);
  if (ext == ".exr") return WriteExr(path, frame);
  throw Error(fmt::format("cannot write '{}': unknown image extension '{}' (expected .png or .exr)", path,
                          ext.empty() ? std::string("none") : ext));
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

  FilePtr file(std::fopen(path.c_str(), "wb"));
  if (!file) throw Error(fmt::format("cannot create '{}': {}", path, std::strerror(errno)));
  PartialFile partial(path);

  PngContext context;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &context, PngError, PngWarning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    throw Error(fmt::format("cannot write '{}': libpng could not allocate its state", path));
  }
  const bool ok = PngWriteAll(png, info, file.get(), frame.width, frame.height, rows.data());
  png_destroy_write_struct(&png, &info);
  if (!ok) throw Error(fmt::format("cannot write '{}': {}", path, context.message));
  // Buffered data reaches the disk only here, so a full disk shows up now.
  if (std::fclose(file.release()) != 0) throw Error(fmt::format("cannot write '{}': {}", path, std::strerror(errno)));
  partial.Keep();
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
  if (width == 0 || height == 0 || static_cast<uint64_t>(width) * height > RenderSettings::kMaxPixels ||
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
  // OpenEXR opens the file itself; checking first gives the same wording as the PNG path.
  {
    FilePtr probe(std::fopen(path.c_str(), "wb"));
    if (!probe) throw Error(fmt::format("cannot create '{}': {}", path, std::strerror(errno)));
  }
  PartialFile partial(path);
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

    Imf::OutputFile file(path.c_str(), header);
    file.setFrameBuffer(buffer);
    file.writePixels(height);
  } catch (const std::exception& e) {
    throw Error(fmt::format("cannot write '{}': {}", path, e.what()));
  }
  partial.Keep();
}

Frame ReadExr(const std::string& path) {
  try {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i window = file.header().dataWindow();
    const int64_t width = static_cast<int64_t>(window.max.x) - window.min.x + 1;
    const int64_t height = static_cast<int64_t>(window.max.y) - window.min.y + 1;
    if (width <= 0 || height <= 0 || static_cast<uint64_t>(width * height) > RenderSettings::kMaxPixels)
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

// SPDX-License-Identifier: LGPL-3.0-or-later
#include <fmt/format.h>
#include <rendergirl/error.h>
#include <rendergirl/log.h>
#include <rendergirl/obj_loader.h>
#include <tiny_obj_loader.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <new>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>

// tinyobjloader accepts "v 1.0" (missing coordinates become 0), reads "f 1 x 3"
// through atoi, turns "nan" into 0 and names no line for most problems. So the
// text is validated here first, line by line, and only text that passed is
// handed to tinyobjloader. tinyobjloader keeps a face's vertex count in an
// unsigned char, so the validator's own counts split its index list into faces.

namespace rg {

std::string EscapeExcerpt(std::string_view text, size_t maxChars) {
  const bool cut = text.size() > maxChars;
  if (cut) text = text.substr(0, maxChars);
  std::string out;
  out.reserve(text.size() + 8);
  for (size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
      ++i;
      continue;
    }
    if (c == 0) {
      out += "\\0";
      ++i;
      continue;
    }
    if (c == '\t') {
      out += "\\t";
      ++i;
      continue;
    }
    // A well-formed UTF-8 sequence (no overlong forms, no surrogates) is kept.
    size_t len = 0;
    if (c >= 0xC2 && c <= 0xDF)
      len = 2;
    else if (c >= 0xE0 && c <= 0xEF)
      len = 3;
    else if (c >= 0xF0 && c <= 0xF4)
      len = 4;
    bool valid = len > 0 && i + len <= text.size();
    for (size_t k = 1; valid && k < len; ++k) valid = (static_cast<unsigned char>(text[i + k]) & 0xC0) == 0x80;
    // C1 controls (U+0080..U+009F) are escaped like C0 ones.
    if (valid && c == 0xC2 && static_cast<unsigned char>(text[i + 1]) < 0xA0) valid = false;
    if (valid && len >= 3) {
      const unsigned char c1 = static_cast<unsigned char>(text[i + 1]);
      if ((c == 0xE0 && c1 < 0xA0) || (c == 0xED && c1 >= 0xA0) || (c == 0xF0 && c1 < 0x90) ||
          (c == 0xF4 && c1 >= 0x90))
        valid = false;
    }
    if (valid) {
      out.append(text.substr(i, len));
      i += len;
      continue;
    }
    out += fmt::format("\\x{:02x}", c);
    ++i;
  }
  if (cut) out += "...";
  return out;
}

namespace {

constexpr size_t kMaxNonFiniteWarnings = 10;
constexpr size_t kMaxQuotedChars = 60;
/// Warnings of one kind listed in full before the rest are summarised.
constexpr size_t kMaxWarningsPerKind = 5;
/// Characters of a path built from scene text that messages show.
constexpr size_t kMaxQuotedPathChars = 200;

/// Splits text into lines the way tinyobjloader's safeGetline does ("\n",
/// "\r\n" and a lone "\r" all end a line), so line numbers agree with it.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : m_text(text) {}

  bool Next(std::string_view& line) {
    if (m_pos >= m_text.size()) return false;
    const size_t end = m_text.find_first_of("\r\n", m_pos);
    if (end == std::string_view::npos) {
      line = m_text.substr(m_pos);
      m_pos = m_text.size();
    } else {
      line = m_text.substr(m_pos, end - m_pos);
      m_pos = end + 1;
      if (m_text[end] == '\r' && m_pos < m_text.size() && m_text[m_pos] == '\n') ++m_pos;
    }
    ++m_number;
    return true;
  }

  size_t Number() const { return m_number; }

 private:
  std::string_view m_text;
  size_t m_pos = 0;
  size_t m_number = 0;
};

bool IsBlank(char c) {
  return c == ' ' || c == '\t';
}

std::string_view TrimBlanks(std::string_view s) {
  while (!s.empty() && IsBlank(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsBlank(s.back())) s.remove_suffix(1);
  return s;
}

/// Splits on spaces and tabs (the only separators tinyobjloader knows).
void Tokenize(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsBlank(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !IsBlank(line[i])) ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
}

/// Drops a trailing "# comment" (tinyobjloader reads a fixed number of values
/// from number lines and ignores what follows).
size_t CountUntilComment(const std::vector<std::string_view>& tokens, size_t first) {
  size_t n = first;
  while (n < tokens.size() && tokens[n].front() != '#') ++n;
  return n - first;
}

/// A short, escaped excerpt of a scene line for messages.
std::string Quote(std::string_view line) {
  return EscapeExcerpt(TrimBlanks(line), kMaxQuotedChars);
}

/// A token (index, number, name) from a scene line, escaped and cut short.
std::string Q(std::string_view token) {
  return EscapeExcerpt(token, kMaxQuotedChars);
}

/// Collects warnings; after kMaxWarningsPerKind of one kind the rest are only
/// counted, and Finish() adds one "... and N more like this" line per kind.
class WarningList {
 public:
  explicit WarningList(std::vector<std::string>& out) : m_out(out) {}

  void Add(const std::string& kind, std::string message) {
    auto it = std::find_if(m_kinds.begin(), m_kinds.end(), [&](const auto& k) { return k.first == kind; });
    if (it == m_kinds.end()) {
      m_kinds.emplace_back(kind, 0);
      it = m_kinds.end() - 1;
    }
    if (++it->second <= kMaxWarningsPerKind) m_out.push_back(std::move(message));
  }

  void Finish(const std::string& path) {
    for (const auto& [kind, count] : m_kinds)
      if (count > kMaxWarningsPerKind)
        m_out.push_back(fmt::format("{}: ... and {} more like this ({})", path, count - kMaxWarningsPerKind, kind));
    m_kinds.clear();
  }

 private:
  std::vector<std::string>& m_out;
  std::vector<std::pair<std::string, size_t>> m_kinds;
};

[[noreturn]] void Fail(const std::string& path, size_t line, const std::string& reason) {
  throw Error(fmt::format("{}:{}: {}", path, line, reason));
}

/// Value of a well-formed decimal that does not fit a double: +-inf when it
/// overflows, +-0 when it underflows (decided by its decimal magnitude).
double OutOfRangeValue(std::string_view s) {
  const bool negative = !s.empty() && s.front() == '-';
  size_t i = (!s.empty() && (s.front() == '-' || s.front() == '+')) ? 1 : 0;
  int64_t magnitude = 0;
  bool seenNonZero = false;
  for (; i < s.size() && s[i] >= '0' && s[i] <= '9'; ++i) {
    if (s[i] != '0') seenNonZero = true;
    if (seenNonZero) ++magnitude;
  }
  if (i < s.size() && s[i] == '.') {
    for (++i; i < s.size() && s[i] >= '0' && s[i] <= '9'; ++i) {
      if (seenNonZero) continue;
      if (s[i] != '0')
        seenNonZero = true;
      else
        --magnitude;
    }
  }
  int64_t exponent = 0;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    const bool negativeExponent = i < s.size() && s[i] == '-';
    if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
    for (; i < s.size() && s[i] >= '0' && s[i] <= '9'; ++i)
      exponent = std::min<int64_t>(exponent * 10 + (s[i] - '0'), 1'000'000'000);
    if (negativeExponent) exponent = -exponent;
  }
  const double value = magnitude + exponent > 0 ? std::numeric_limits<double>::infinity() : 0.0;
  return negative ? -value : value;
}

/// Parses a whole token as a real number. Accepts tinyobjloader's grammar plus
/// nan/inf spellings; rejects trailing characters ("1.0x"), commas and hex.
bool ParseReal(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
    if (!s.empty() && (s.front() == '+' || s.front() == '-')) return false;
  }
  if (s.empty()) return false;
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, out, std::chars_format::general);
  if (ptr != end) return false;
  if (ec == std::errc()) return true;
  if (ec != std::errc::result_out_of_range) return false;
  out = OutOfRangeValue(s);
  return true;
}

/// Narrows to float; values past its range become infinite (a plain cast of
/// such a double is undefined behaviour).
float ToFloat(double v) {
  if (std::abs(v) > static_cast<double>(std::numeric_limits<float>::max()))
    return v > 0.0 ? std::numeric_limits<float>::infinity() : -std::numeric_limits<float>::infinity();
  return static_cast<float>(v);
}

enum class IndexStatus { Ok, NotNumeric, Huge };

IndexStatus ParseIndex(std::string_view s, int64_t& out) {
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
    if (!s.empty() && s.front() == '-') return IndexStatus::NotNumeric;
  }
  if (s.empty()) return IndexStatus::NotNumeric;
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, out);
  if (ptr != end || (ec != std::errc() && ec != std::errc::result_out_of_range)) return IndexStatus::NotNumeric;
  // Anything past int32 is out of range for tinyobjloader's int indices anyway.
  if (ec == std::errc::result_out_of_range || out > std::numeric_limits<int32_t>::max() ||
      out < -static_cast<int64_t>(std::numeric_limits<int32_t>::max()))
    return IndexStatus::Huge;
  return IndexStatus::Ok;
}

const char* FileKind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

/// Reads a regular file whole. `shown` is the name messages use. FIFOs and
/// devices are refused before any read (a FIFO would block, /dev/zero never
/// ends); the open itself does not block (O_NONBLOCK).
std::string ReadFile(const std::string& path, const std::string& shown) {
  struct Fd {
    int fd;
    ~Fd() {
      if (fd >= 0) ::close(fd);
    }
  } file{::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY)};
  if (file.fd < 0) throw Error(fmt::format("cannot open '{}': {}", shown, std::strerror(errno)));
  struct stat st {};
  if (::fstat(file.fd, &st) != 0) throw Error(fmt::format("cannot read '{}': {}", shown, std::strerror(errno)));
  if (!S_ISREG(st.st_mode))
    throw Error(fmt::format("cannot read '{}': it is {}, not a regular file", shown, FileKind(st.st_mode)));
  std::string text;
  try {
    if (st.st_size > 0) text.reserve(static_cast<size_t>(st.st_size));
    char buffer[1 << 16];
    for (;;) {
      const ssize_t n = ::read(file.fd, buffer, sizeof buffer);
      if (n < 0) {
        if (errno == EINTR || errno == EAGAIN) continue;
        throw Error(fmt::format("cannot read '{}': {}", shown, std::strerror(errno)));
      }
      if (n == 0) break;
      text.append(buffer, static_cast<size_t>(n));
    }
  } catch (const std::bad_alloc&) {
    throw Error(fmt::format("cannot read '{}': out of memory after {} bytes", shown, text.size()));
  }
  return text;
}

/// tinyobjloader would read a UTF-8 byte order mark as part of the first statement.
void StripByteOrderMark(std::string& text) {
  if (text.size() >= 3 && text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
}

/// tinyobjloader's JoinPath: the OBJ's directory (as written) plus the name.
std::string JoinPath(const std::string& dir, const std::string& name) {
  if (dir.empty()) return name;
  return dir.back() == '/' ? dir + name : dir + "/" + name;
}

/// tinyobjloader's SplitString for mtllib: spaces separate, '\' escapes, and
/// the last (possibly empty) piece is always kept.
std::vector<std::string> SplitMtllib(std::string_view s) {
  std::vector<std::string> names;
  std::string token;
  bool escaping = false;
  for (char c : s) {
    if (escaping) {
      escaping = false;
    } else if (c == '\\') {
      escaping = true;
      continue;
    } else if (c == ' ') {
      if (!token.empty()) names.push_back(token);
      token.clear();
      continue;
    }
    token += c;
  }
  names.push_back(token);
  return names;
}

/// A NUL byte never belongs in an OBJ or MTL statement (tinyobjloader would
/// stop reading the line there): refuse the line, quoting it escaped.
void RefuseNul(const std::string& path, size_t line, std::string_view raw) {
  const size_t nul = raw.find('\0');
  if (nul == std::string_view::npos) return;
  Fail(path, line,
       fmt::format("NUL byte at column {}; is this a text file? ('{}')", nul + 1, Quote(raw)));
}

/// The MTL values the validating pass read for one material. Absent fields
/// keep rg::Material's defaults (tinyobjloader would give Kd 0, illum 0, Ni 1).
struct MtlRecord {
  std::string name;
  std::optional<Vec3> kd, ks, ke;
  std::optional<float> ns, d, tr, ni, pr, pm;
  std::optional<int> illum;
};

/// One MTL file that tinyobjloader will be given, already validated.
struct MtlFile {
  std::string name;  ///< as written after mtllib
  std::string path;  ///< resolved path, used in messages
  std::string text;
};

class MtlValidator {
 public:
  MtlValidator(const std::string& path, WarningList& warnings) : m_path(path), m_warnings(warnings) {}

  /// Validates `text` and appends one record per material tinyobjloader's
  /// LoadMtl will produce, in the same order.
  void Run(std::string_view text, std::vector<MtlRecord>& records) {
    LineReader lines(text);
    std::string_view raw;
    std::vector<std::string_view> tokens;
    MtlRecord current;
    while (lines.Next(raw)) {
      m_line = lines.Number();
      const std::string_view line = TrimBlanks(raw);
      if (line.empty() || line.front() == '#') continue;
      RefuseNul(m_path, m_line, raw);
      // LoadMtl flushes the previous material only when it has a name, and
      // always flushes the last one.
      if (line.size() > 6 && line.substr(0, 6) == "newmtl" && IsBlank(line[6])) {
        if (!current.name.empty()) records.push_back(std::move(current));
        current = MtlRecord{};
        current.name = std::string(line.substr(7));
        continue;
      }
      Tokenize(line, tokens);
      const std::string_view key = tokens[0];
      if (key == "Kd")
        current.kd = Colour(tokens, raw);
      else if (key == "Ks")
        current.ks = Colour(tokens, raw);
      else if (key == "Ke")
        current.ke = Colour(tokens, raw);
      else if (key == "Ka" || key == "Kt" || key == "Tf")
        Colour(tokens, raw);
      else if (key == "Ns")
        current.ns = Scalar(tokens, raw);
      else if (key == "Ni")
        current.ni = Scalar(tokens, raw);
      else if (key == "Pr")
        current.pr = Scalar(tokens, raw);
      else if (key == "Pm")
        current.pm = Scalar(tokens, raw);
      else if (key == "d")
        current.d = Scalar(tokens, raw);
      else if (key == "Tr")
        current.tr = Scalar(tokens, raw);
      else if (key == "illum")
        current.illum = Illum(tokens, raw);
    }
    records.push_back(std::move(current));
  }

 private:
  double Number(std::string_view token, std::string_view key, std::string_view raw) {
    double v = 0.0;
    if (!ParseReal(token, v))
      Fail(m_path, m_line, fmt::format("malformed number '{}' in '{}' statement ('{}')", Q(token), key, Quote(raw)));
    if (!std::isfinite(ToFloat(v)))
      Fail(m_path, m_line, fmt::format("non-finite value '{}' in '{}' statement ('{}')", Q(token), key, Quote(raw)));
    return v;
  }

  std::optional<Vec3> Colour(const std::vector<std::string_view>& tokens, std::string_view raw) {
    const std::string_view key = tokens[0];
    const size_t n = CountUntilComment(tokens, 1);
    if (n >= 1 && (tokens[1] == "spectral" || tokens[1] == "xyz")) {
      Warn(fmt::format("'{} {}' colours are not supported; the default is used", Q(key), tokens[1]));
      return std::nullopt;
    }
    if (n != 1 && n != 3)
      Fail(m_path, m_line, fmt::format("'{}' needs 1 or 3 numbers, found {} ('{}')", Q(key), n, Quote(raw)));
    const float r = ToFloat(Number(tokens[1], key, raw));
    // The MTL specification: "Kd r" means r for all three channels.
    if (n == 1) return Vec3{r, r, r};
    return Vec3{r, ToFloat(Number(tokens[2], key, raw)), ToFloat(Number(tokens[3], key, raw))};
  }

  std::optional<float> Scalar(const std::vector<std::string_view>& tokens, std::string_view raw) {
    const std::string_view key = tokens[0];
    size_t first = 1;
    if (key == "d" && tokens.size() > 1 && tokens[1] == "-halo") {
      Warn("'d -halo' is not supported; the value is used as plain dissolve");
      first = 2;
    }
    const size_t n = CountUntilComment(tokens, first);
    if (n != 1) Fail(m_path, m_line, fmt::format("'{}' needs 1 number, found {} ('{}')", Q(key), n, Quote(raw)));
    return ToFloat(Number(tokens[first], key, raw));
  }

  std::optional<int> Illum(const std::vector<std::string_view>& tokens, std::string_view raw) {
    const size_t n = CountUntilComment(tokens, 1);
    if (n != 1) Fail(m_path, m_line, fmt::format("'illum' needs 1 integer, found {} ('{}')", n, Quote(raw)));
    int64_t v = 0;
    const IndexStatus status = ParseIndex(tokens[1], v);
    if (status == IndexStatus::NotNumeric)
      Fail(m_path, m_line, fmt::format("malformed integer '{}' in 'illum' statement ('{}')", Q(tokens[1]), Quote(raw)));
    if (status == IndexStatus::Huge) v = -1;  // reported below as written
    if (v < 0 || v > 10) {
      Warn(fmt::format("illumination model {} is not one of 0..10; the default is used", Q(tokens[1])));
      return std::nullopt;
    }
    return static_cast<int>(v);
  }

  void Warn(const std::string& what) {
    m_warnings.Add("unsupported MTL statements", fmt::format("{}:{}: {}", m_path, m_line, what));
  }

  const std::string& m_path;
  WarningList& m_warnings;
  size_t m_line = 0;
};

/// What the validating pass learnt about the OBJ.
struct ObjSummary {
  uint64_t vertices = 0, texcoords = 0, normals = 0;
  std::vector<std::pair<uint64_t, Vec3>> nonFinite;  ///< 0-based vertex, exact value
  std::vector<MtlFile> mtlFiles;                     ///< in the order tinyobjloader loads them
  std::vector<MtlRecord> materials;                  ///< in tinyobjloader's material order
  std::vector<uint32_t> faceSizes;                   ///< vertices of each 'f' line, in file order
  uint64_t lines = 0, points = 0;                    ///< 'l' and 'p' statements
  size_t firstForeignLine = 0;                       ///< first statement that is no OBJ keyword (0: none)
  std::string firstForeignText;                      ///< its excerpt
  std::vector<std::string> warnings;
};

/// Statement keywords of the OBJ format (and tinyobjloader's "t"): a file
/// without geometry whose statements are none of these is not taken for an OBJ.
bool IsObjKeyword(std::string_view key) {
  static const std::set<std::string_view> kKeywords = {
      "v",     "vt",    "vn",    "vp",   "f",     "fo",        "l",         "p",        "o",     "g",
      "s",     "mg",    "usemtl", "mtllib", "maplib", "usemap", "cstype",   "deg",      "bmat",  "step",
      "curv",  "curv2", "surf",  "parm", "trim",  "hole",      "scrv",      "sp",       "end",   "con",
      "lod",   "ctech", "stech", "bevel", "c_interp", "d_interp", "shadow_obj", "trace_obj", "call", "csh",
      "t"};
  return kKeywords.count(key) > 0;
}

class ObjValidator {
 public:
  ObjValidator(const std::string& path, const ObjLoadOptions& options, ObjSummary& out)
      : m_path(path), m_options(options), m_out(out), m_warnings(out.warnings) {
    // ObjReader::ParseFromFile searches MTL files next to the OBJ as written.
    const size_t slash = path.find_last_of("/\\");
    if (slash != std::string::npos) m_dir = path.substr(0, slash);
  }

  void Run(std::string_view text) {
    LineReader lines(text);
    std::string_view raw;
    std::vector<std::string_view> tokens;
    while (lines.Next(raw)) {
      m_line = lines.Number();
      const std::string_view line = TrimBlanks(raw);
      if (line.empty() || line.front() == '#') continue;
      RefuseNul(m_path, m_line, raw);
      // tinyobjloader matches these two by prefix, not by token.
      if (line.size() > 6 && line.substr(0, 6) == "mtllib" && IsBlank(line[6])) {
        Mtllib(raw.substr(raw.find("mtllib") + 7));
        continue;
      }
      if (line.substr(0, 6) == "usemtl") {
        Usemtl(line.substr(6));
        continue;
      }
      Tokenize(line, tokens);
      const std::string_view key = tokens[0];
      if (key == "v") {
        Vertex(tokens, raw);
      } else if (key == "vn") {
        Reals(tokens, raw, 3, 3, m_out.normals);
      } else if (key == "vt") {
        Reals(tokens, raw, 1, 3, m_out.texcoords);
      } else if (key == "f") {
        Element(tokens, raw, 3, "face");
        m_out.faceSizes.push_back(static_cast<uint32_t>(tokens.size() - 1));
      } else if (key == "l") {
        Element(tokens, raw, 1, "line");
        ++m_out.lines;
      } else if (key == "p") {
        Element(tokens, raw, 1, "point");
        ++m_out.points;
      } else if (m_out.firstForeignLine == 0 && !IsObjKeyword(key)) {
        m_out.firstForeignLine = m_line;
        m_out.firstForeignText = Quote(raw);
      }
    }
    if (m_out.nonFinite.size() > kMaxNonFiniteWarnings)
      m_out.warnings.push_back(
          fmt::format("{}: {} vertices have a non-finite coordinate in all (only the first {} are listed)", m_path,
                      m_out.nonFinite.size(), kMaxNonFiniteWarnings));
    m_warnings.Finish(m_path);
  }

 private:
  void Vertex(const std::vector<std::string_view>& tokens, std::string_view raw) {
    const size_t n = CountUntilComment(tokens, 1);
    if (n < 3)
      Fail(m_path, m_line,
           fmt::format("'v' line has {} coordinate{}, 3 are needed ('{}')", n, n == 1 ? "" : "s", Quote(raw)));
    double xyz[3] = {0.0, 0.0, 0.0};
    for (size_t i = 0; i < n; ++i) {
      double value = 0.0;
      if (!ParseReal(tokens[1 + i], value))
        Fail(m_path, m_line, fmt::format("malformed number '{}' in 'v' line ('{}')", Q(tokens[1 + i]), Quote(raw)));
      if (i < 3) xyz[i] = value;
    }
    const Vec3 p{ToFloat(xyz[0]), ToFloat(xyz[1]), ToFloat(xyz[2])};
    ++m_out.vertices;
    if (!IsFinite(p)) {
      if (m_out.nonFinite.size() < kMaxNonFiniteWarnings)
        m_out.warnings.push_back(
            fmt::format("{}:{}: vertex {} has a non-finite coordinate ({} {} {}); it is kept and its "
                        "triangles are left out of the BVH",
                        m_path, m_line, m_out.vertices, p.x, p.y, p.z));
      m_out.nonFinite.emplace_back(m_out.vertices - 1, p);
    }
  }

  void Reals(const std::vector<std::string_view>& tokens, std::string_view raw, size_t minCount, size_t maxCount,
             uint64_t& counter) {
    const std::string_view key = tokens[0];
    const size_t n = CountUntilComment(tokens, 1);
    if (n < minCount || n > maxCount) {
      const std::string needed =
          minCount == maxCount ? fmt::format("{}", minCount) : fmt::format("{} to {}", minCount, maxCount);
      Fail(m_path, m_line,
           fmt::format("'{}' line has {} number{}, {} expected ('{}')", key, n, n == 1 ? "" : "s", needed, Quote(raw)));
    }
    for (size_t i = 0; i < n; ++i) {
      double value = 0.0;
      if (!ParseReal(tokens[1 + i], value))
        Fail(m_path, m_line,
             fmt::format("malformed number '{}' in '{}' line ('{}')", Q(tokens[1 + i]), key, Quote(raw)));
    }
    ++counter;
  }

  void Element(const std::vector<std::string_view>& tokens, std::string_view raw, size_t minCount, const char* what) {
    const size_t n = tokens.size() - 1;
    if (n < minCount)
      Fail(m_path, m_line,
           fmt::format("{} has {} {}, at least {} {} needed ('{}')", what, n, n == 1 ? "vertex" : "vertices", minCount,
                       minCount == 1 ? "is" : "are", Quote(raw)));
    if (n > std::numeric_limits<uint32_t>::max())
      Fail(m_path, m_line, fmt::format("{} has {} vertices, more than 2^32 - 1", what, n));
    for (size_t i = 1; i < tokens.size(); ++i) ElementVertex(tokens[i], what);
  }

  /// One "v", "v/vt", "v//vn" or "v/vt/vn" reference.
  void ElementVertex(std::string_view token, const char* what) {
    if (token.front() == '#')
      Fail(m_path, m_line,
           fmt::format("{} vertex '{}' is not an index (comments must be on their own line)", what, Q(token)));
    std::string_view parts[3];
    size_t count = 0;
    size_t start = 0;
    for (;;) {
      const size_t slash = token.find('/', start);
      if (count == 3)
        Fail(m_path, m_line, fmt::format("{} vertex '{}' has more than three '/'-separated indices", what, Q(token)));
      parts[count++] = token.substr(start, slash == std::string_view::npos ? std::string_view::npos : slash - start);
      if (slash == std::string_view::npos) break;
      start = slash + 1;
    }
    CheckIndex(token, parts[0], "vertex", "vertices", m_out.vertices, what);
    if (count >= 2 && !(count == 3 && parts[1].empty()))
      CheckIndex(token, parts[1], "texture coordinate", "texture coordinates", m_out.texcoords, what);
    if (count == 3) CheckIndex(token, parts[2], "normal", "normals", m_out.normals, what);
  }

  void CheckIndex(std::string_view token, std::string_view text, const char* kind, const char* kinds, uint64_t defined,
                  const char* what) {
    int64_t index = 0;
    const IndexStatus status = ParseIndex(text, index);
    if (status == IndexStatus::NotNumeric)
      Fail(m_path, m_line,
           text.empty() ? fmt::format("{} vertex '{}' has an empty {} index", what, Q(token), kind)
                        : fmt::format("{} vertex '{}' has a non-numeric {} index '{}'", what, Q(token), kind, Q(text)));
    // A value past int64 leaves `index` unset: it is reported as written, never as 0.
    if (status != IndexStatus::Huge && index == 0)
      Fail(m_path, m_line,
           fmt::format("{} vertex '{}' has {} index 0; OBJ indices start at 1 (negative ones count back)", what,
                       Q(token), kind));
    const uint64_t magnitude = index < 0 ? static_cast<uint64_t>(-index) : static_cast<uint64_t>(index);
    if (status == IndexStatus::Huge || magnitude > defined)
      Fail(m_path, m_line,
           fmt::format("{} vertex '{}': {} index {} is out of range ({} {} defined before this line)", what, Q(token),
                       kind, Q(text), defined, defined == 1 ? kind : kinds));
  }

  void Mtllib(std::string_view rest) {
    bool found = false;
    std::string tried;
    const std::vector<std::string> names = SplitMtllib(rest);
    for (const std::string& name : names) {
      if (m_loadedMtl.count(name)) {
        found = true;
        continue;
      }
      if (name.empty()) continue;
      // Messages name the library as tinyobjloader would look for it.
      const std::string shown =
          EscapeExcerpt(name.front() == '/' ? name : JoinPath(m_dir, name), kMaxQuotedPathChars);
      const ScenePathResolution where = ResolveScenePath(m_dir, name, m_options.allowOutsidePaths);
      if (where.status != ScenePathResolution::Status::Ok) {
        if (where.status == ScenePathResolution::Status::Outside) m_refusedOutside = true;
        tried += fmt::format("{}'{}' ({})", tried.empty() ? "" : ", ", shown, where.reason);
        continue;
      }
      std::string text;
      try {
        text = ReadFile(where.path, shown);
      } catch (const Error& e) {
        tried += fmt::format("{}'{}' ({})", tried.empty() ? "" : ", ", shown, e.what());
        continue;
      }
      StripByteOrderMark(text);
      MtlValidator(shown, m_warnings).Run(text, m_out.materials);
      for (size_t i = m_recordsSeen; i < m_out.materials.size(); ++i) m_materialNames.insert(m_out.materials[i].name);
      m_recordsSeen = m_out.materials.size();
      m_out.mtlFiles.push_back(MtlFile{name, shown, std::move(text)});
      m_loadedMtl.insert(name);
      found = true;
      break;
    }
    if (!found) {
      m_missingLibrary = true;
      m_warnings.Add("material libraries not read",
                     fmt::format("{}:{}: material library '{}' not read (looked for {}); faces use the default "
                                 "material{}",
                                 m_path, m_line, Quote(rest), tried.empty() ? "no file name" : tried,
                                 m_refusedOutside && !m_options.allowOutsidePaths
                                     ? "; files outside the scene's directory are read only when allowed "
                                       "(--allow-outside-paths)"
                                     : ""));
    }
  }

  void Usemtl(std::string_view rest) {
    rest = TrimBlanks(rest);
    const std::string name(rest.substr(0, rest.find_first_of(" \t")));
    // A missing library was reported already; its materials need no warning each.
    if (m_missingLibrary || m_materialNames.count(name)) return;
    if (m_warnedMaterials.insert(name).second)
      m_warnings.Add("undefined materials",
                     fmt::format("{}:{}: material '{}' is not defined by a loaded MTL file; its faces use the "
                                 "default material",
                                 m_path, m_line, Q(name)));
  }

  const std::string& m_path;
  const ObjLoadOptions& m_options;
  ObjSummary& m_out;
  WarningList m_warnings;
  std::string m_dir;
  size_t m_line = 0;
  std::set<std::string> m_loadedMtl;
  std::set<std::string> m_materialNames;
  std::set<std::string> m_warnedMaterials;
  size_t m_recordsSeen = 0;
  bool m_missingLibrary = false;
  bool m_refusedOutside = false;
};

/// Serves the MTL files the validator already read, so tinyobjloader parses
/// exactly the bytes that were checked.
class ValidatedMtlReader : public tinyobj::MaterialReader {
 public:
  explicit ValidatedMtlReader(const std::vector<MtlFile>& files) : m_files(files) {}

  bool operator()(const std::string& matId, std::vector<tinyobj::material_t>* materials,
                  std::map<std::string, int>* matMap, std::string* warn, std::string* err) override {
    for (const MtlFile& f : m_files) {
      if (f.name != matId) continue;
      std::istringstream stream(f.text);
      tinyobj::LoadMtl(matMap, materials, &stream, warn, err);
      return true;
    }
    return false;
  }

 private:
  const std::vector<MtlFile>& m_files;
};

Material ToMaterial(const tinyobj::material_t& t, const MtlRecord* record) {
  Material m;
  m.name = t.name;
  if (!record) {
    // Only reached if the validator and tinyobjloader disagree on the material list.
    m.kd = {t.diffuse[0], t.diffuse[1], t.diffuse[2]};
    m.ks = {t.specular[0], t.specular[1], t.specular[2]};
    m.ke = {t.emission[0], t.emission[1], t.emission[2]};
    m.ns = t.shininess;
    m.d = t.dissolve;
    m.ni = t.ior;
    m.illum = t.illum;
    return m;
  }
  // The validator's numbers are used: tinyobjloader reads "Kd 1" as (1, 0, 0)
  // and "d -halo 0.5" as 0, and gives absent fields zeros instead of defaults.
  if (record->kd) m.kd = *record->kd;
  if (record->ks) m.ks = *record->ks;
  if (record->ke) m.ke = *record->ke;
  if (record->ns) m.ns = *record->ns;
  if (record->ni) m.ni = *record->ni;
  if (record->illum) m.illum = *record->illum;
  if (record->pr) m.roughness = std::clamp(*record->pr, 0.0f, 1.0f);
  if (record->pm) m.metallic = std::clamp(*record->pm, 0.0f, 1.0f);
  // As in tinyobjloader: d wins over Tr, and Tr is 1 - d.
  if (record->d)
    m.d = *record->d;
  else if (record->tr)
    m.d = 1.0f - *record->tr;
  return m;
}

/// An absolute path with "//", "." and ".." folded by text alone (".." at the
/// root stays at the root, as the kernel does).
std::string LexicallyNormal(std::string_view p) {
  std::vector<std::string_view> parts;
  size_t i = 0;
  while (i < p.size()) {
    while (i < p.size() && p[i] == '/') ++i;
    const size_t start = i;
    while (i < p.size() && p[i] != '/') ++i;
    const std::string_view part = p.substr(start, i - start);
    if (part.empty() || part == ".") continue;
    if (part == "..") {
      if (!parts.empty()) parts.pop_back();
      continue;
    }
    parts.push_back(part);
  }
  std::string out;
  for (std::string_view part : parts) {
    out += '/';
    out += part;
  }
  return out.empty() ? "/" : out;
}

bool InsideDir(const std::string& base, const std::string& p) {
  if (base == "/") return true;
  return p.size() >= base.size() && p.compare(0, base.size(), base) == 0 &&
         (p.size() == base.size() || p[base.size()] == '/');
}

/// A binary file's first bytes say more than its first bad line would.
void RefuseKnownBinary(const std::string& path, std::string_view text) {
  struct Magic {
    std::string_view bytes;
    const char* what;
  };
  static constexpr Magic kMagic[] = {{"\x1f\x8b", "gzip-compressed; decompress it first"},
                                     {"PK\x03\x04", "a ZIP archive; extract the OBJ first"},
                                     {"BZh", "bzip2-compressed; decompress it first"},
                                     {"\xfd" "7zXZ", "xz-compressed; decompress it first"},
                                     {"\x28\xb5\x2f\xfd", "zstd-compressed; decompress it first"},
                                     {"7z\xbc\xaf", "a 7-Zip archive; extract the OBJ first"},
                                     {"\x89PNG", "a PNG image, not an OBJ file"},
                                     {"\x7f" "ELF", "an executable, not an OBJ file"}};
  for (const Magic& m : kMagic)
    if (text.substr(0, m.bytes.size()) == m.bytes) throw Error(fmt::format("{}: the file is {}", path, m.what));
}

}  // namespace

ScenePathResolution ResolveScenePath(const std::string& sceneDir, std::string_view name, bool allowOutside) {
  using Status = ScenePathResolution::Status;
  ScenePathResolution r;
  if (name.empty()) {
    r.reason = "an empty file name";
    return r;
  }
  const std::string shown = EscapeExcerpt(name, kMaxQuotedPathChars);
  if (name.find('\0') != std::string_view::npos) {
    r.reason = fmt::format("'{}' holds a NUL byte", shown);
    return r;
  }
  if (name.size() >= PATH_MAX) {
    r.reason = fmt::format("a name of {} bytes is too long for a path", name.size());
    return r;
  }
  const std::string dir = sceneDir.empty() ? std::string(".") : sceneDir;
  if (dir.find('\0') != std::string::npos || dir.size() >= PATH_MAX) {
    r.reason = "the scene's directory is not a valid path";
    return r;
  }
  char buffer[PATH_MAX];
  if (!::realpath(dir.c_str(), buffer)) {
    r.status = Status::NotFound;
    r.reason = fmt::format("the scene's directory '{}' cannot be resolved: {}",
                           EscapeExcerpt(dir, kMaxQuotedPathChars), std::strerror(errno));
    return r;
  }
  const std::string base = buffer;
  std::string joined = name.front() == '/' ? std::string(name) : base + "/" + std::string(name);
  if (joined.size() >= PATH_MAX) {
    r.reason = fmt::format("'{}' is too long for a path", shown);
    return r;
  }
  if (!allowOutside && !InsideDir(base, LexicallyNormal(joined))) {
    r.status = Status::Outside;
    r.reason = fmt::format("outside the scene's directory '{}'", EscapeExcerpt(base, kMaxQuotedPathChars));
    return r;
  }
  if (!::realpath(joined.c_str(), buffer)) {
    r.status = Status::NotFound;
    r.reason = std::strerror(errno);
    return r;
  }
  const std::string real = buffer;
  if (!allowOutside && !InsideDir(base, real)) {
    r.status = Status::Outside;
    r.reason = fmt::format("a symbolic link leads outside the scene's directory '{}'",
                           EscapeExcerpt(base, kMaxQuotedPathChars));
    return r;
  }
  r.status = Status::Ok;
  r.path = real;
  return r;
}

ObjLoadReport LoadObj(const std::string& path, Scene& scene, const ObjLoadOptions& options) {
  std::string text = ReadFile(path, path);
  if (text.empty())
    throw Error(fmt::format("{}: the file is empty (0 bytes); an empty scene needs at least a comment line", path));
  RefuseKnownBinary(path, text);
  StripByteOrderMark(text);

  ObjSummary summary;
  ObjValidator(path, options, summary).Run(text);
  if (summary.vertices == 0 && summary.firstForeignLine != 0)
    throw Error(fmt::format("{}:{}: no geometry statements in the file, and this line is not OBJ ('{}'); is it an "
                            "OBJ file?",
                            path, summary.firstForeignLine, summary.firstForeignText));
  if (summary.vertices == 0)
    summary.warnings.push_back(fmt::format("{}: the file has no geometry statements; the scene is empty", path));
  else if (summary.faceSizes.empty())
    summary.warnings.push_back(
        fmt::format("{}: {} vertices but no faces ('f'); nothing of this file will be visible", path, summary.vertices));

  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warn, err;
  bool ok = false;
  {
    std::istringstream stream(std::move(text));
    ValidatedMtlReader mtlReader(summary.mtlFiles);
    try {
      ok = tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &stream, &mtlReader, /*triangulate=*/false,
                            /*default_vcols_fallback=*/false);
    } catch (const std::exception& e) {
      throw Error(fmt::format("{}: tinyobjloader failed: {}", path, e.what()));
    }
  }
  if (!ok) throw Error(fmt::format("{}: tinyobjloader failed: {}", path, EscapeExcerpt(TrimBlanks(err), 500)));
  if (!warn.empty()) LogDebug("{}: tinyobjloader: {}", path, EscapeExcerpt(TrimBlanks(warn), 500));

  const size_t vertexCount = attrib.vertices.size() / 3;
  if (vertexCount != summary.vertices)
    throw Error(fmt::format("{}: tinyobjloader read {} vertices where {} 'v' lines were validated", path, vertexCount,
                            summary.vertices));
  if (scene.Normals().size() + attrib.normals.size() / 3 > static_cast<size_t>(std::numeric_limits<int32_t>::max()))
    throw Error(fmt::format("{}: too many normals for 32-bit normal indices", path));

  std::vector<Vec3> positions(vertexCount);
  for (size_t i = 0; i < vertexCount; ++i)
    positions[i] = {attrib.vertices[3 * i], attrib.vertices[3 * i + 1], attrib.vertices[3 * i + 2]};
  // tinyobjloader reads "nan" and "inf" as 0; keep what the file says.
  for (const auto& [index, value] : summary.nonFinite) positions[index] = value;
  std::vector<Vec3> normals(attrib.normals.size() / 3);
  for (size_t i = 0; i < normals.size(); ++i)
    normals[i] = {attrib.normals[3 * i], attrib.normals[3 * i + 1], attrib.normals[3 * i + 2]};

  const bool recordsMatch =
      summary.materials.size() == materials.size() &&
      std::equal(materials.begin(), materials.end(), summary.materials.begin(),
                 [](const tinyobj::material_t& t, const MtlRecord& r) { return t.name == r.name; });
  if (!recordsMatch && !materials.empty())
    LogDebug("{}: validated MTL records do not match tinyobjloader's materials; using its values", path);

  // Build every triangle before touching the scene, so a failure leaves it as it was.
  const uint32_t vertexBase = static_cast<uint32_t>(scene.Vertices().size());
  const int32_t normalBase = static_cast<int32_t>(scene.Normals().size());
  const uint32_t materialBase = static_cast<uint32_t>(scene.Materials().size());
  struct PendingMesh {
    std::string name;
    std::vector<Triangle> triangles;
  };
  std::vector<PendingMesh> meshes;
  uint64_t triangleCount = 0;
  // Shapes hold the faces in file order; the validator's counts are the real
  // ones (tinyobjloader's num_face_vertices wraps at 256).
  size_t nextFace = 0;
  auto disagree = [&](const char* what) {
    return Error(fmt::format("{}: internal error: tinyobjloader's faces disagree with the validated ones ({})", path,
                             what));
  };
  for (const tinyobj::shape_t& shape : shapes) {
    PendingMesh mesh{shape.name, {}};
    const auto& m = shape.mesh;
    size_t offset = 0;
    for (size_t face = 0; face < m.num_face_vertices.size(); ++face) {
      if (nextFace >= summary.faceSizes.size()) throw disagree("more faces");
      const size_t n = summary.faceSizes[nextFace++];
      if (static_cast<unsigned char>(n) != m.num_face_vertices[face] || offset + n > m.indices.size())
        throw disagree("vertex counts");
      const int materialId = face < m.material_ids.size() ? m.material_ids[face] : -1;
      const uint32_t material =
          materialId >= 0 && static_cast<size_t>(materialId) < materials.size() ? materialBase + materialId : 0;
      // Our own fan (0, k, k + 1): tinyobjloader's triangulation cuts quads along
      // the shorter diagonal and clips ears for larger polygons, which would make
      // triangle ids depend on vertex positions.
      for (size_t k = 1; k + 1 < n; ++k) {
        Triangle t;
        const tinyobj::index_t corners[3] = {m.indices[offset], m.indices[offset + k], m.indices[offset + k + 1]};
        for (int c = 0; c < 3; ++c) {
          t.v[c] = vertexBase + static_cast<uint32_t>(corners[c].vertex_index);
          t.n[c] = corners[c].normal_index >= 0 ? normalBase + corners[c].normal_index : -1;
        }
        t.material = material;
        mesh.triangles.push_back(t);
      }
      offset += n;
    }
    if (offset != m.indices.size()) throw disagree("index count");
    if (mesh.triangles.empty()) continue;  // a shape of only lines or points
    triangleCount += mesh.triangles.size();
    meshes.push_back(std::move(mesh));
  }

  if (nextFace != summary.faceSizes.size()) throw disagree("fewer faces");

  ObjLoadReport report;
  report.warnings = std::move(summary.warnings);

  scene.AddVertices(positions);
  scene.AddNormals(normals);
  for (size_t i = 0; i < materials.size(); ++i)
    scene.AddMaterial(ToMaterial(materials[i], recordsMatch ? &summary.materials[i] : nullptr));
  for (const PendingMesh& mesh : meshes) {
    const uint32_t index = scene.AddMesh(mesh.name, mesh.triangles);
    scene.AddInstance(index, Mat4::Identity(), mesh.name);
  }

  report.meshes = static_cast<uint32_t>(meshes.size());
  report.triangles = static_cast<uint32_t>(triangleCount);
  report.materials = static_cast<uint32_t>(materials.size());
  report.nonFiniteVertices = static_cast<uint32_t>(summary.nonFinite.size());
  for (const std::string& w : report.warnings) LogWarning("{}", w);
  return report;
}

}  // namespace rg

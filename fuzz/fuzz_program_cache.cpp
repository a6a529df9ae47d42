// SPDX-License-Identifier: LGPL-3.0-or-later
// Fuzzes the program cache loader (device/program.h): the header, lengths
// and checksum parse of a cache file, on arbitrary bytes. Decoding must never
// crash or read outside the input; it either refuses with a reason or gives
// a key and a binary that lie inside the input and re-encode to exactly the
// input. Any bytes encoded as a key and a binary decode back to them, and
// any single flipped bit of that encoding is refused.
#include <rendergirl/log.h>

#include "device/program.h"
#include "fuzz_common.h"

#include <cstdint>
#include <string>
#include <string_view>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  rg::SetLogLevel(rg::LogLevel::Error);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using rg::fuzz::Require;
  const std::string_view input(reinterpret_cast<const char*>(data), size);

  rg::cl::CacheEntry entry;
  const std::string why = rg::cl::DecodeCacheEntry(input, entry);
  if (why.empty()) {
    Require(!entry.binary.empty(), "an accepted entry holds a binary");
    Require(entry.key.data() >= input.data() && entry.key.data() + entry.key.size() <= input.data() + input.size(),
            "the key lies inside the input");
    Require(entry.binary.data() >= input.data() &&
                entry.binary.data() + entry.binary.size() <= input.data() + input.size(),
            "the binary lies inside the input");
    Require(rg::cl::EncodeCacheEntry(entry.key, entry.binary) == input, "an accepted entry re-encodes to its input");
  } else {
    Require(entry.key.empty() && entry.binary.empty(), "a refused entry gives nothing");
  }

  // The input split in two, as a key and a binary, must round-trip.
  if (size > 1) {
    const size_t cut = data[0] % size;
    const std::string_view key = input.substr(1, cut), binary = input.substr(1 + cut);
    if (!binary.empty()) {
      const std::string encoded = rg::cl::EncodeCacheEntry(key, binary);
      rg::cl::CacheEntry back;
      Require(rg::cl::DecodeCacheEntry(encoded, back).empty(), "an encoded entry decodes");
      Require(back.key == key && back.binary == binary, "an encoded entry decodes to what was encoded");
      // One flipped bit anywhere (position and bit from the input) is refused.
      std::string flipped = encoded;
      const size_t at = (static_cast<size_t>(data[size - 1]) * 2654435761u + size) % flipped.size();
      flipped[at] = static_cast<char>(flipped[at] ^ (1 << (data[0] & 7)));
      rg::cl::CacheEntry bad;
      Require(!rg::cl::DecodeCacheEntry(flipped, bad).empty(), "a flipped bit is refused");
    }
  }
  return 0;
}

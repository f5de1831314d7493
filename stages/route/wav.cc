#include "stages/route/wav.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "common/error.h"

namespace strata::route {
namespace fs = std::filesystem;

namespace {

constexpr const char* kConvert = "convert with: sox IN -r 16000 -c 1 -b 16 -e signed OUT.wav";

uint32_t U32(const uint8_t* b) {
  return uint32_t{b[0]} | uint32_t{b[1]} << 8 | uint32_t{b[2]} << 16 | uint32_t{b[3]} << 24;
}
uint16_t U16(const uint8_t* b) { return static_cast<uint16_t>(b[0] | b[1] << 8); }

std::string Printable(const uint8_t* b, size_t n) {
  std::string s;
  for (size_t i = 0; i < n; ++i) s.push_back(b[i] >= 32 && b[i] < 127 ? char(b[i]) : '?');
  return s;
}

std::string Seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f", s);
  return text;
}

}  // namespace

Pcm16 ReadCommandWav(const fs::path& path, double max_seconds) {
  std::error_code ec;
  const uint64_t size = fs::file_size(path, ec);
  if (ec) throw ErrorInFile(path, "cannot read the recording: " + ec.message());
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ErrorInFile(path, "cannot open the recording");
  if (size == 0) {
    throw ErrorAtOffset(path, 0, "empty file; expected a RIFF/WAVE recording (16 kHz mono 16-bit)");
  }
  auto read = [&](uint64_t at, uint8_t* out, size_t n) {
    in.seekg(static_cast<std::streamoff>(at));
    in.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n));
    return in.gcount() == static_cast<std::streamsize>(n);
  };
  std::array<uint8_t, 12> riff{};
  const bool whole = read(0, riff.data(), static_cast<size_t>(std::min<uint64_t>(size, 12)));
  if (size < 12 || !whole || std::memcmp(riff.data(), "RIFF", 4) != 0 ||
      std::memcmp(riff.data() + 8, "WAVE", 4) != 0) {
    throw ErrorAtOffset(path, 0,
                        "starts with '" + Printable(riff.data(), std::min<uint64_t>(size, 4)) +
                            "', expected a RIFF/WAVE file (16 kHz mono 16-bit PCM)");
  }
  bool have_format = false;
  uint64_t at = 12;
  while (true) {
    std::array<uint8_t, 8> header{};
    if (at + 8 > size || !read(at, header.data(), 8)) {
      throw ErrorAtOffset(path, at,
                          std::string("truncated: the file ends where a chunk header was expected "
                                      "(") +
                              (have_format ? "no data chunk" : "no fmt chunk") + ")");
    }
    const std::string id = Printable(header.data(), 4);
    const uint64_t chunk = U32(header.data() + 4);
    const uint64_t body = at + 8;
    if (id == "data") {
      if (!have_format) throw ErrorAtOffset(path, at, "data chunk before the fmt chunk");
      if (chunk == 0 || chunk == 0xFFFFFFFFu) {
        throw ErrorAtOffset(path, at + 4,
                            "data chunk size " + std::to_string(chunk) +
                                " (a stream that was never finalised); " + kConvert);
      }
      const double seconds = static_cast<double>(chunk) / (2.0 * 16000.0);
      if (seconds > max_seconds) {
        throw ErrorAtOffset(path, at + 4,
                            "data chunk of " + std::to_string(chunk) + " bytes is " +
                                Seconds(seconds) + " s of audio; a spoken command is at most " +
                                Seconds(max_seconds) +
                                " s (cut it with sox IN OUT trim START LEN)");
      }
      if (chunk > size - body) {
        throw ErrorAtOffset(path, at + 4,
                            "truncated: the data chunk holds " + std::to_string(chunk) +
                                " bytes but the file ends " + std::to_string(size - body) +
                                " bytes after its start at offset " + std::to_string(body));
      }
      if (chunk % 2 != 0) {
        throw ErrorAtOffset(path, at + 4,
                            "odd byte count " + std::to_string(chunk) + " in 16-bit data");
      }
      std::vector<uint8_t> bytes(chunk);
      if (!read(body, bytes.data(), bytes.size())) {
        throw ErrorAtOffset(path, body, "cannot read the data chunk");
      }
      Pcm16 out;
      out.sample_rate_hz = 16000;
      out.samples.resize(chunk / 2);
      for (size_t i = 0; i < out.samples.size(); ++i) {
        out.samples[i] = static_cast<int16_t>(U16(bytes.data() + 2 * i));
      }
      return out;
    }
    if (chunk > size - body) {
      throw ErrorAtOffset(path, at + 4,
                          "truncated: chunk '" + id + "' of " + std::to_string(chunk) +
                              " bytes runs past the end of the file (" +
                              std::to_string(size - body) + " bytes left)");
    }
    if (id == "fmt ") {
      if (chunk < 16 || chunk > 64) {
        throw ErrorAtOffset(path, at + 4,
                            "fmt chunk of " + std::to_string(chunk) + " bytes, expected 16 to 64");
      }
      std::array<uint8_t, 64> f{};
      if (!read(body, f.data(), chunk)) throw ErrorAtOffset(path, body, "cannot read fmt chunk");
      uint16_t format = U16(f.data());
      // WAVE_FORMAT_EXTENSIBLE keeps the real format in the first two bytes of its sub-format.
      if (format == 0xFFFE && chunk >= 40) format = U16(f.data() + 24);
      const uint16_t channels = U16(f.data() + 2), bits = U16(f.data() + 14);
      const uint32_t rate = U32(f.data() + 4);
      if (format != 1) {
        throw ErrorAtOffset(
            path, body,
            "audio format " + std::to_string(format) + ", expected 1 (integer PCM); " + kConvert);
      }
      if (channels != 1) {
        throw ErrorAtOffset(path, body + 2,
                            std::to_string(channels) + " channels, expected 1 (mono); " + kConvert);
      }
      if (rate != 16000) {
        throw ErrorAtOffset(path, body + 4,
                            "sample rate " + std::to_string(rate) +
                                " Hz, expected 16000 Hz (the en-us model's rate); " + kConvert);
      }
      if (bits != 16) {
        throw ErrorAtOffset(path, body + 14,
                            std::to_string(bits) + " bits per sample, expected 16; " + kConvert);
      }
      have_format = true;
    }
    at = body + chunk + (chunk & 1u);  // chunks are padded to even sizes
  }
}

}  // namespace strata::route

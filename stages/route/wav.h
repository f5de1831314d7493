#pragma once
// The spoken command's audio: a RIFF/WAVE file of 16 kHz, mono, 16-bit PCM, what the en-us
// acoustic model was trained on. Anything else is refused with the byte offset of the field that
// is wrong and what was expected (a resampled or stereo file would be decoded into a wrong
// destination rather than fail). The file is read chunk by chunk: only the headers and a data
// chunk of at most `max_seconds` are ever held in memory, so a 10-minute or an hour-long
// recording is refused from its header in bounded memory.
#include <cstdint>
#include <filesystem>
#include <vector>

namespace strata::route {

struct Pcm16 {
  int sample_rate_hz = 0;
  std::vector<int16_t> samples;
};

// Reads `path`; throws Error naming the file and byte offset for an empty, truncated or non-RIFF
// file, a format other than PCM 1 channel 16 kHz 16 bits, and a recording longer than
// `max_seconds`.
Pcm16 ReadCommandWav(const std::filesystem::path& path, double max_seconds);

}  // namespace strata::route

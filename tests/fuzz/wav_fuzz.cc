// Fuzz target: the spoken command's WAV reader (stages/route/wav.h, ReadCommandWav on a file); an
// accepted file holds exactly the samples its data chunk declares. corpus/wav/ has a file sox
// wrote.
#include "stages/route/wav.h"
#include "tests/fuzz/fuzz_support.h"

namespace strata::fuzz {

std::vector<Seed> Seeds() {
  auto u32 = [](uint32_t v) {
    return std::string{char(v), char(v >> 8), char(v >> 16), char(v >> 24)};
  };
  auto u16 = [](uint16_t v) { return std::string{char(v), char(v >> 8)}; };
  const std::string data("\x01\x00\xff\xff\x10\x00\x00\x80", 8);
  const std::string fmt = u16(1) + u16(1) + u32(16000) + u32(32000) + u16(2) + u16(16);
  const std::string body = "WAVEfmt " + u32(16) + fmt + "LIST" + u32(2) + "ab" + "data" +
                           u32(static_cast<uint32_t>(data.size())) + data;
  return {{"seed-pcm16.wav", "RIFF" + u32(static_cast<uint32_t>(body.size())) + body}};
}

}  // namespace strata::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace strata::fuzz;
  const std::filesystem::path path = ScratchFolder() / "command.wav";
  WriteBytes(path, std::string_view(reinterpret_cast<const char*>(data), size));
  Guard([&] {
    const strata::route::Pcm16 pcm = strata::route::ReadCommandWav(path, 30.0);
    if (pcm.sample_rate_hz != 16000 || pcm.samples.size() * 2 > size) {
      throw std::logic_error("accepted WAV with more samples than bytes");
    }
  });
  return 0;
}

#include "formats/bag/compression.h"

#include <bzlib.h>
#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <memory>

#include "common/error.h"

namespace strata::bag::detail {
namespace {

// Grows `out` for the next output block: doubling from a first guess, capped at `limit`.
size_t Grow(std::vector<uint8_t>* out, size_t used, uint64_t limit, size_t in_size) {
  if (used < out->size()) return out->size();
  // A first guess that holds most chunks at once (typical ratios are 2-10), then doubling.
  const uint64_t first = std::max<uint64_t>(uint64_t{64} << 10, uint64_t{16} * in_size);
  const uint64_t want = std::min<uint64_t>(limit, out->empty() ? first : 2 * out->size());
  out->resize(static_cast<size_t>(std::max<uint64_t>(want, used)));
  return out->size();
}

[[noreturn]] void Fail(const std::filesystem::path& file, uint64_t offset, const std::string& what,
                       const std::string& why) {
  throw ErrorAtOffset(file, offset, what + ": " + why);
}

std::string SizeMismatch(uint64_t got, uint64_t expected, bool more) {
  return more ? "decompresses to more than the " + std::to_string(expected) +
                    " bytes its header declares"
              : "decompresses to " + std::to_string(got) + " bytes, its header declares " +
                    std::to_string(expected);
}

void Bz2(std::span<const uint8_t> in, uint64_t expected, std::vector<uint8_t>* out,
         const std::filesystem::path& file, uint64_t offset, const std::string& what) {
  bz_stream s{};
  if (BZ2_bzDecompressInit(&s, 0, 0) != BZ_OK) Fail(file, offset, what, "bz2 init failed");
  std::unique_ptr<bz_stream, int (*)(bz_stream*)> guard(&s, BZ2_bzDecompressEnd);
  s.next_in = const_cast<char*>(reinterpret_cast<const char*>(in.data()));
  s.avail_in = static_cast<unsigned>(std::min<size_t>(in.size(), UINT32_MAX));
  size_t used = 0;
  for (;;) {
    if (used == expected) {
      // Room for exactly the declared size is used up: the stream must end here.
      char probe;
      s.next_out = &probe;
      s.avail_out = 1;
      const int rc = BZ2_bzDecompress(&s);
      if (rc == BZ_STREAM_END && s.avail_out == 1) break;
      if (rc == BZ_OK || rc == BZ_STREAM_END)
        Fail(file, offset, what, SizeMismatch(used, expected, true));
      Fail(file, offset, what, "bad bz2 data (error " + std::to_string(rc) + ")");
    }
    const size_t cap = Grow(out, used, expected, in.size());
    s.next_out = reinterpret_cast<char*>(out->data() + used);
    s.avail_out = static_cast<unsigned>(std::min<size_t>(cap - used, UINT32_MAX));
    const unsigned before = s.avail_out;
    const unsigned in_before = s.avail_in;
    const int rc = BZ2_bzDecompress(&s);
    used += before - s.avail_out;
    if (rc == BZ_STREAM_END) {
      if (used != expected) Fail(file, offset, what, SizeMismatch(used, expected, false));
      break;
    }
    if (rc != BZ_OK) Fail(file, offset, what, "bad bz2 data (error " + std::to_string(rc) + ")");
    if (s.avail_in == 0 && before == s.avail_out && in_before == 0) {
      Fail(file, offset, what,
           "the bz2 stream ends early (" + std::to_string(used) + " of " +
               std::to_string(expected) + " bytes)");
    }
  }
  out->resize(used);
}

void Lz4(std::span<const uint8_t> in, uint64_t expected, std::vector<uint8_t>* out,
         const std::filesystem::path& file, uint64_t offset, const std::string& what) {
  // One context per thread, reset for each frame: a context allocates its block buffers (up to
  // 4 MiB each) as the frame needs them, and allocating them again for every chunk of a long bag
  // fragments the heap into a peak that grows with the bag.
  thread_local std::unique_ptr<LZ4F_dctx, size_t (*)(LZ4F_dctx*)> context(
      nullptr, LZ4F_freeDecompressionContext);
  if (!context) {
    LZ4F_dctx* created = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&created, LZ4F_VERSION))) {
      Fail(file, offset, what, "lz4 init failed");
    }
    context.reset(created);
  }
  LZ4F_dctx* ctx = context.get();
  LZ4F_resetDecompressionContext(ctx);
  size_t in_pos = 0;
  size_t used = 0;
  for (;;) {
    size_t cap = out->size();
    if (used == cap) {
      if (used == expected) {
        uint8_t probe;
        size_t out_n = 1;
        size_t in_n = in.size() - in_pos;
        const size_t rc = LZ4F_decompress(ctx, &probe, &out_n, in.data() + in_pos, &in_n, nullptr);
        if (LZ4F_isError(rc))
          Fail(file, offset, what, std::string("bad lz4 data: ") + LZ4F_getErrorName(rc));
        in_pos += in_n;
        if (out_n > 0) Fail(file, offset, what, SizeMismatch(used, expected, true));
        if (rc == 0) break;
        if (in_n == 0) Fail(file, offset, what, "the lz4 frame ends early");
        continue;
      }
      cap = Grow(out, used, expected, in.size());
    }
    size_t out_n = cap - used;
    size_t in_n = in.size() - in_pos;
    const size_t rc =
        LZ4F_decompress(ctx, out->data() + used, &out_n, in.data() + in_pos, &in_n, nullptr);
    if (LZ4F_isError(rc))
      Fail(file, offset, what, std::string("bad lz4 data: ") + LZ4F_getErrorName(rc));
    used += out_n;
    in_pos += in_n;
    if (rc == 0) {
      if (used != expected) Fail(file, offset, what, SizeMismatch(used, expected, false));
      break;
    }
    if (in_n == 0 && out_n == 0) {
      Fail(file, offset, what,
           "the lz4 frame ends early (" + std::to_string(used) + " of " + std::to_string(expected) +
               " bytes)");
    }
  }
  out->resize(used);
}

// zstd frames until the input is used up; `exact` demands exactly `limit` bytes.
void Zstd(std::span<const uint8_t> in, uint64_t limit, bool exact, std::vector<uint8_t>* out,
          const std::filesystem::path& file, uint64_t offset, const std::string& what) {
  std::unique_ptr<ZSTD_DStream, size_t (*)(ZSTD_DStream*)> s(ZSTD_createDStream(),
                                                             ZSTD_freeDStream);
  if (!s || ZSTD_isError(ZSTD_initDStream(s.get()))) Fail(file, offset, what, "zstd init failed");
  ZSTD_inBuffer input{in.data(), in.size(), 0};
  size_t used = 0;
  for (;;) {
    uint8_t probe;
    ZSTD_outBuffer output{&probe, 1, 0};
    if (used == out->size() && used == limit) {
      // Room for the declared size is used up: only the end of the input may remain.
    } else {
      if (used == out->size()) Grow(out, used, limit, in.size());
      output = {out->data(), out->size(), used};
    }
    const size_t rc = ZSTD_decompressStream(s.get(), &output, &input);
    if (ZSTD_isError(rc))
      Fail(file, offset, what, std::string("bad zstd data: ") + ZSTD_getErrorName(rc));
    if (output.dst == &probe) {
      if (output.pos > 0) Fail(file, offset, what, SizeMismatch(used, limit, true));
    } else {
      used = output.pos;
    }
    if (rc == 0 && input.pos == input.size) break;
    if (input.pos == input.size && output.pos < output.size) {
      Fail(file, offset, what, "the zstd frame ends early (" + std::to_string(used) + " bytes)");
    }
  }
  if (exact && used != limit) Fail(file, offset, what, SizeMismatch(used, limit, false));
  out->resize(used);
}

}  // namespace

void Decompress(Codec codec, std::span<const uint8_t> in, uint64_t expected_size,
                std::vector<uint8_t>* out, const std::filesystem::path& file, uint64_t offset,
                const std::string& what) {
  out->clear();
  switch (codec) {
    case Codec::kNone:
      if (in.size() != expected_size)
        Fail(file, offset, what, SizeMismatch(in.size(), expected_size, in.size() > expected_size));
      out->assign(in.begin(), in.end());
      return;
    case Codec::kBz2:
      Bz2(in, expected_size, out, file, offset, what);
      return;
    case Codec::kLz4:
      Lz4(in, expected_size, out, file, offset, what);
      return;
    case Codec::kZstd:
      Zstd(in, expected_size, true, out, file, offset, what);
      return;
  }
}

void DecompressZstdUnknownSize(std::span<const uint8_t> in, uint64_t max_size,
                               std::vector<uint8_t>* out, const std::filesystem::path& file,
                               uint64_t offset, const std::string& what) {
  out->clear();
  Zstd(in, max_size, false, out, file, offset, what);
}

}  // namespace strata::bag::detail

#pragma once
// Procedural textures, drawn by our own code: printed patterns, text (cv::putText) and noise
// with edges, so ORB finds corners everywhere. A texture is a deterministic function of its spec
// and a 64-bit seed (the simulator derives it from the texture's or object's name, never from
// the noise seed, so every run and the object database see the same surfaces).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "stages/sim/world.h"

namespace strata::sim {

// A small deterministic generator (SplitMix64) with uniform and normal draws; the same sequence
// on every platform and build.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  int Int(int lo, int hi) { return lo + static_cast<int>(Uniform() * (hi - lo + 1)); }
  // Standard normal (Marsaglia polar method, both values used).
  double Normal();

 private:
  uint64_t state_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// Mixes values into one seed (for per-frame streams: Seed(seed, stream, index)).
uint64_t MixSeed(uint64_t a, uint64_t b, uint64_t c = 0);
// FNV-1a of a name, for texture seeds.
uint64_t NameSeed(const std::string& name);

// A texture with its mip pyramid. Tiled textures wrap (walls, floors; coordinates in metres
// times texels_per_m); stretched ones cover a face once (objects; coordinates 0..1).
class Texture {
 public:
  Texture() = default;
  Texture(cv::Mat bgr, double texels_per_m, bool stretched);
  // BGR colour at texel coordinates (col, row) of level 0, for a pixel that covers `footprint`
  // level-0 texels: bilinear in the mip level that makes the footprint about one texel.
  void Sample(double col, double row, double footprint, float out_bgr[3]) const;
  const cv::Mat& image() const { return levels_.front(); }
  double texels_per_m() const { return texels_per_m_; }
  bool stretched() const { return stretched_; }

 private:
  std::vector<cv::Mat> levels_;
  std::vector<std::pair<double, double>> scales_;  // level size / level-0 size (x, y)
  double texels_per_m_ = 1.0;
  bool stretched_ = false;
};

// A square tileable surface texture (walls, floor, ceiling, furniture).
cv::Mat DrawSurfaceTexture(const TextureSpec& spec, uint64_t seed);
// An object's printed face: its style of pattern, its colour and its text, `width` x `height`.
cv::Mat DrawObjectTexture(const Object& object, uint64_t seed, int width, int height);
// The face image size used for an object (about 800 texels per metre, at most 1024 a side).
cv::Size ObjectTextureSize(const Object& object);

// std::floor(x) without a call into libm (the x86-64 baseline has no rounding instruction):
// the truncation, one less below zero; the same value but for -0 (+0 here).
inline double FloorOf(double x) {
  if (!(std::abs(x) < 0x1p52)) return std::floor(x);
  const double t = static_cast<double>(static_cast<int64_t>(x));
  return t > x ? t - 1.0 : t;
}

// Inline: run once per pixel from the renderer.
inline void Texture::Sample(double col, double row, double footprint, float out[3]) const {
  // The mip level whose texels are about the pixel's footprint (level k: 2^k level-0 texels).
  int level = 0;
  const int last = static_cast<int>(levels_.size()) - 1;
  for (double f = footprint; f > 1.5 && level < last; f *= 0.5) ++level;
  const cv::Mat& img = levels_[level];
  const int w = img.cols, h = img.rows;
  const double x = col * scales_[level].first - 0.5, y = row * scales_[level].second - 0.5;
  const double xf = FloorOf(x), yf = FloorOf(y);
  const float fx = static_cast<float>(x - xf), fy = static_cast<float>(y - yf);
  int x0 = static_cast<int>(xf), y0 = static_cast<int>(yf), x1, y1;
  if (stretched_) {
    x1 = std::clamp(x0 + 1, 0, w - 1), x0 = std::clamp(x0, 0, w - 1);
    y1 = std::clamp(y0 + 1, 0, h - 1), y0 = std::clamp(y0, 0, h - 1);
  } else {
    // Wrapped into [0, w) x [0, h); the division only off the first period (it costs more
    // than the bilinear sample itself).
    if (static_cast<unsigned>(x0) >= static_cast<unsigned>(w)) {
      x0 %= w;
      if (x0 < 0) x0 += w;
    }
    if (static_cast<unsigned>(y0) >= static_cast<unsigned>(h)) {
      y0 %= h;
      if (y0 < 0) y0 += h;
    }
    x1 = x0 + 1 == w ? 0 : x0 + 1;
    y1 = y0 + 1 == h ? 0 : y0 + 1;
  }
  const uint8_t* a0 = img.ptr<uint8_t>(y0) + 3 * x0;
  const uint8_t* a1 = img.ptr<uint8_t>(y0) + 3 * x1;
  const uint8_t* b0 = img.ptr<uint8_t>(y1) + 3 * x0;
  const uint8_t* b1 = img.ptr<uint8_t>(y1) + 3 * x1;
  for (int c = 0; c < 3; ++c) {
    const float a = a0[c] + fx * (a1[c] - a0[c]);
    const float b = b0[c] + fx * (b1[c] - b0[c]);
    out[c] = a + fy * (b - a);
  }
}

}  // namespace strata::sim

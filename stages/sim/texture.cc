#include "stages/sim/texture.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/imgproc.hpp>

namespace strata::sim {

double Rng::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  // Marsaglia's polar method: two normals per accepted point, no trigonometry.
  double u, v, s;
  do {
    u = 2.0 * Uniform() - 1.0;
    v = 2.0 * Uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double f = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * f;
  has_spare_ = true;
  return u * f;
}

uint64_t MixSeed(uint64_t a, uint64_t b, uint64_t c) {
  Rng r(a ^ 0x5851f42d4c957f2dULL);
  uint64_t h = r.Next();
  Rng r2(h ^ (b * 0x9e3779b97f4a7c15ULL));
  h = r2.Next();
  Rng r3(h ^ (c * 0xc2b2ae3d27d4eb4fULL + 0x165667b19e3779f9ULL));
  return r3.Next();
}

uint64_t NameSeed(const std::string& name) {
  uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : name) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

Texture::Texture(cv::Mat bgr, double texels_per_m, bool stretched)
    : texels_per_m_(texels_per_m), stretched_(stretched) {
  levels_.push_back(std::move(bgr));
  while (levels_.back().cols > 8 && levels_.back().rows > 8) {
    cv::Mat next;
    cv::pyrDown(levels_.back(), next);
    levels_.push_back(next);
  }
  for (const cv::Mat& level : levels_) {
    scales_.emplace_back(level.cols / static_cast<double>(levels_[0].cols),
                         level.rows / static_cast<double>(levels_[0].rows));
  }
}

namespace {

cv::Scalar Bgr(const std::array<int, 3>& rgb, double jitter = 0.0, Rng* rng = nullptr) {
  auto j = [&](int v) {
    const double d = rng != nullptr ? rng->Uniform(-jitter, jitter) : 0.0;
    return std::clamp(v + d, 0.0, 255.0);
  };
  return cv::Scalar(j(rgb[2]), j(rgb[1]), j(rgb[0]));
}

cv::Scalar RandomColor(Rng& rng) {
  return cv::Scalar(rng.Int(0, 255), rng.Int(0, 255), rng.Int(0, 255));
}

// Fine noise with edges: thresholded blurred noise ("stains") plus per-texel grain.
void AddGrain(cv::Mat& img, Rng& rng, double grain, double stain_alpha, double blur_px) {
  cv::Mat noise(img.rows, img.cols, CV_32F);
  for (int r = 0; r < img.rows; ++r) {
    float* p = noise.ptr<float>(r);
    for (int c = 0; c < img.cols; ++c) p[c] = static_cast<float>(rng.Uniform());
  }
  cv::Mat blurred;
  cv::GaussianBlur(noise, blurred, cv::Size(), std::max(0.5, blur_px), 0, cv::BORDER_REFLECT);
  double lo, hi;
  cv::minMaxLoc(blurred, &lo, &hi);
  const float threshold = static_cast<float>(lo + 0.62 * (hi - lo));
  for (int r = 0; r < img.rows; ++r) {
    uint8_t* p = img.ptr<uint8_t>(r);
    const float* n = noise.ptr<float>(r);
    const float* b = blurred.ptr<float>(r);
    for (int c = 0; c < img.cols; ++c) {
      const float stain = b[c] > threshold ? static_cast<float>(1.0 - stain_alpha) : 1.0f;
      const float g = static_cast<float>(1.0 + grain * (n[c] - 0.5));
      for (int k = 0; k < 3; ++k) {
        p[3 * c + k] = cv::saturate_cast<uint8_t>(p[3 * c + k] * stain * g);
      }
    }
  }
}

void DrawPoster(cv::Mat& img, Rng& rng, const std::string& text, int size) {
  const int font = cv::FONT_HERSHEY_DUPLEX;
  const double scale = size / 40.0;
  const int thickness = std::max(1, size / 18);
  int baseline = 0;
  const cv::Size ts = cv::getTextSize(text, font, scale, thickness, &baseline);
  const int w = ts.width + size, h = ts.height + baseline + size;
  if (w >= img.cols || h >= img.rows) return;
  const int x = rng.Int(0, img.cols - w - 1), y = rng.Int(0, img.rows - h - 1);
  cv::rectangle(img, cv::Rect(x, y, w, h), cv::Scalar(235, 235, 235), cv::FILLED);
  cv::rectangle(img, cv::Rect(x, y, w, h), cv::Scalar(30, 30, 30), std::max(2, size / 12));
  cv::putText(img, text, cv::Point(x + size / 2, y + size / 2 + ts.height), font, scale,
              cv::Scalar(20, 20, 120), thickness, cv::LINE_AA);
}

void DrawPrints(cv::Mat& img, Rng& rng, int count, int min_size, int max_size,
                const cv::Scalar& accent) {
  for (int i = 0; i < count; ++i) {
    const cv::Point c(rng.Int(0, img.cols - 1), rng.Int(0, img.rows - 1));
    const int s = rng.Int(min_size, max_size);
    const cv::Scalar color = rng.Uniform() < 0.5 ? accent : RandomColor(rng);
    const int thick = rng.Uniform() < 0.5 ? cv::FILLED : std::max(1, s / 8);
    switch (rng.Int(0, 3)) {
      case 0:
        cv::circle(img, c, s / 2, color, thick, cv::LINE_AA);
        break;
      case 1:
        cv::rectangle(img, cv::Rect(c.x - s / 2, c.y - s / 3, s, 2 * s / 3), color, thick);
        break;
      case 2: {
        std::vector<cv::Point> tri = {c, c + cv::Point(s, rng.Int(-s, s)),
                                      c + cv::Point(rng.Int(-s, s), s)};
        cv::fillConvexPoly(img, tri, color, cv::LINE_AA);
        break;
      }
      default:
        cv::line(img, c, c + cv::Point(rng.Int(-s, s), rng.Int(-s, s)), color, std::max(1, s / 6),
                 cv::LINE_AA);
    }
  }
}

}  // namespace

cv::Mat DrawSurfaceTexture(const TextureSpec& spec, uint64_t seed) {
  Rng rng(seed);
  const double repeat_v = spec.repeat_v_m > 0 ? spec.repeat_v_m : spec.repeat_m;
  const int nx = std::max(16, static_cast<int>(std::lround(spec.texels_per_m * spec.repeat_m)));
  const int ny = std::max(16, static_cast<int>(std::lround(spec.texels_per_m * repeat_v)));
  const double tpm = spec.texels_per_m;
  const double area_m2 = spec.repeat_m * repeat_v;
  cv::Mat img(ny, nx, CV_8UC3, Bgr(spec.color));
  const cv::Scalar accent = Bgr(spec.accent);
  if (spec.pattern == "tiles") {
    // Square tiles of about 0.3 m with grout lines, each tile's shade jittered.
    const int tiles_x = std::max(1, static_cast<int>(std::lround(spec.repeat_m / 0.3)));
    const int tiles_y = std::max(1, static_cast<int>(std::lround(repeat_v / 0.3)));
    const double step_x = nx / static_cast<double>(tiles_x);
    const double step_y = ny / static_cast<double>(tiles_y);
    for (int i = 0; i < tiles_x; ++i) {
      for (int j = 0; j < tiles_y; ++j) {
        const cv::Rect r(static_cast<int>(i * step_x), static_cast<int>(j * step_y),
                         static_cast<int>(step_x) + 1, static_cast<int>(step_y) + 1);
        cv::rectangle(img, r, Bgr(spec.color, 35, &rng), cv::FILLED);
        cv::rectangle(img, r, accent, std::max(1, static_cast<int>(0.008 * tpm)));
      }
    }
    DrawPrints(img, rng, static_cast<int>(area_m2 * 6), static_cast<int>(0.02 * tpm),
               static_cast<int>(0.08 * tpm), accent);
    AddGrain(img, rng, 0.25, 0.18, 0.03 * tpm);
  } else if (spec.pattern == "bricks") {
    const double bw = 0.25 * tpm, bh = 0.085 * tpm;
    const int rows = std::max(1, static_cast<int>(std::lround(ny / bh)));
    const double rh = ny / static_cast<double>(rows);
    for (int r = 0; r < rows; ++r) {
      const double off = (r % 2) * bw / 2;
      for (double x = -bw + off; x < nx; x += bw) {
        const cv::Rect b(static_cast<int>(x), static_cast<int>(r * rh), static_cast<int>(bw),
                         static_cast<int>(rh));
        cv::rectangle(img, b, Bgr(spec.color, 45, &rng), cv::FILLED);
        cv::rectangle(img, b, accent, std::max(1, static_cast<int>(0.012 * tpm)));
      }
    }
    AddGrain(img, rng, 0.3, 0.15, 0.02 * tpm);
  } else if (spec.pattern == "wallpaper") {
    // Printed shapes of several sizes over a stained base: corners at every scale.
    DrawPrints(img, rng, static_cast<int>(area_m2 * 40), static_cast<int>(0.03 * tpm),
               static_cast<int>(0.25 * tpm), accent);
    AddGrain(img, rng, 0.2, 0.2, 0.05 * tpm);
  } else if (spec.pattern == "wood") {
    for (int r = 0; r < ny; ++r) {
      uint8_t* p = img.ptr<uint8_t>(r);
      for (int c = 0; c < nx; ++c) {
        const double v = 0.85 + 0.15 * std::sin(2 * std::numbers::pi *
                                                (r / (0.02 * tpm) + 3 * std::sin(c * 0.01)));
        for (int k = 0; k < 3; ++k) p[3 * c + k] = cv::saturate_cast<uint8_t>(p[3 * c + k] * v);
      }
    }
    DrawPrints(img, rng, static_cast<int>(area_m2 * 10), static_cast<int>(0.02 * tpm),
               static_cast<int>(0.06 * tpm), accent);
    AddGrain(img, rng, 0.2, 0.15, 0.02 * tpm);
  } else if (spec.pattern == "speckle") {
    AddGrain(img, rng, 0.35, 0.35, 0.02 * tpm);
    AddGrain(img, rng, 0.0, 0.25, 0.06 * tpm);
  } else {  // plain
    AddGrain(img, rng, 0.08, 0.06, 0.1 * tpm);
  }
  for (const std::string& label : spec.labels) {
    DrawPoster(img, rng, label, static_cast<int>(0.12 * tpm));
  }
  return img;
}

cv::Size ObjectTextureSize(const Object& object) {
  const double w = object.size_m.y(), h = object.size_m.z();
  const double tpm = std::min(800.0, 1024.0 / std::max(w, h));
  return {std::max(32, static_cast<int>(std::lround(w * tpm))),
          std::max(32, static_cast<int>(std::lround(h * tpm)))};
}

cv::Mat DrawObjectTexture(const Object& object, uint64_t seed, int width, int height) {
  Rng rng(seed);
  const cv::Scalar base = Bgr(object.color);
  cv::Mat img(height, width, CV_8UC3);
  // Vertical gradient of the base colour.
  for (int r = 0; r < height; ++r) {
    const double f = 0.7 + 0.3 * r / static_cast<double>(height);
    img.row(r).setTo(base * f);
  }
  const int s = std::min(width, height);
  if (object.style == "circles") {
    for (int i = 0; i < 40; ++i) {
      cv::circle(img, cv::Point(rng.Int(0, width), rng.Int(0, height)), rng.Int(s / 40, s / 8),
                 RandomColor(rng), rng.Uniform() < 0.5 ? cv::FILLED : std::max(2, s / 80),
                 cv::LINE_AA);
    }
  } else if (object.style == "stripes") {
    const double angle = rng.Uniform(0.2, 1.2);
    for (int i = -height; i < width + height; i += rng.Int(s / 30, s / 10)) {
      const cv::Point a(i, 0), b(i + static_cast<int>(height * std::tan(angle)), height);
      cv::line(img, a, b, RandomColor(rng), rng.Int(2, std::max(3, s / 25)), cv::LINE_AA);
    }
  } else if (object.style == "grid") {
    const int cells = rng.Int(5, 8);
    for (int i = 0; i < cells; ++i) {
      for (int j = 0; j < cells; ++j) {
        if (rng.Uniform() < 0.45) continue;
        cv::rectangle(
            img,
            cv::Rect(i * width / cells, j * height / cells, width / cells + 1, height / cells + 1),
            RandomColor(rng), cv::FILLED);
      }
    }
  } else if (object.style == "waves") {
    for (int k = 0; k < 14; ++k) {
      std::vector<cv::Point> pts;
      const double amp = rng.Uniform(0.02, 0.08) * height, freq = rng.Uniform(2, 7);
      const double y0 = rng.Uniform(0, height), phase = rng.Uniform(0, 6.28);
      for (int x = 0; x <= width; x += 4) {
        pts.emplace_back(x, static_cast<int>(y0 + amp * std::sin(freq * 6.28 * x / width + phase)));
      }
      cv::polylines(img, pts, false, RandomColor(rng), rng.Int(2, std::max(3, s / 40)),
                    cv::LINE_AA);
    }
  } else {  // stars
    for (int i = 0; i < 25; ++i) {
      const cv::Point c(rng.Int(0, width), rng.Int(0, height));
      const double r_out = rng.Uniform(s / 30.0, s / 9.0), rot = rng.Uniform(0, 6.28);
      std::vector<cv::Point> star;
      for (int k = 0; k < 10; ++k) {
        const double r = k % 2 == 0 ? r_out : 0.45 * r_out;
        const double a = rot + k * std::numbers::pi / 5;
        star.emplace_back(c.x + static_cast<int>(r * std::cos(a)),
                          c.y + static_cast<int>(r * std::sin(a)));
      }
      cv::fillPoly(img, std::vector<std::vector<cv::Point>>{star}, RandomColor(rng), cv::LINE_AA);
    }
  }
  // Small printed marks everywhere (corners at a fine scale), then the name, large.
  DrawPrints(img, rng, 60, s / 50, s / 14, cv::Scalar(20, 20, 20));
  const int font = cv::FONT_HERSHEY_TRIPLEX;
  int baseline = 0;
  double scale = 1.0;
  const int thickness = std::max(2, s / 60);
  cv::Size ts = cv::getTextSize(object.text, font, scale, thickness, &baseline);
  scale = 0.8 * width / std::max(1, ts.width);
  scale = std::min(scale, 0.18 * height / std::max(1, ts.height));
  ts = cv::getTextSize(object.text, font, scale, thickness, &baseline);
  const cv::Point org((width - ts.width) / 2, height / 2 + ts.height / 2);
  cv::rectangle(img,
                cv::Rect(org.x - s / 30, org.y - ts.height - s / 30, ts.width + s / 15,
                         ts.height + baseline + s / 15),
                cv::Scalar(245, 245, 245), cv::FILLED);
  cv::putText(img, object.text, org, font, scale, cv::Scalar(10, 10, 10), thickness, cv::LINE_AA);
  cv::rectangle(img, cv::Rect(0, 0, width, height), cv::Scalar(15, 15, 15), std::max(3, s / 40));
  AddGrain(img, rng, 0.12, 0.1, s / 60.0);
  return img;
}

}  // namespace strata::sim

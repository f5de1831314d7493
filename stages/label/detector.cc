#include "stages/label/detector.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <bit>
#include <cstring>
#if defined(__x86_64__)
#include <immintrin.h>
#endif
#include "common/error.h"

namespace strata::label {
namespace {

struct KnnResult {
  std::vector<int> best, best_distance, second_distance;  // per query
  std::vector<int> best_for_train;  // nearest query of each train (mutual check only)
};

// Brute-force Hamming k=2 search of 256-bit descriptors, ties to the lower index. The hardware
// popcount (every x86-64 since 2008) is several times faster than cv::BFMatcher here; the
// generic path gives the same distances where it is missing. The nearest query of each train
// descriptor (for the mutual check) is tracked only when asked: it costs a load and a store
// per pair. Train descriptors are read four at a time from one contiguous copy.
template <bool kHardware, bool kMutual>
void KnnLoop(const cv::Mat& query, const cv::Mat& train, KnnResult* r) {
  constexpr int kMax = 1 << 20;
  const int nq = query.rows, nt = train.rows;
  r->best.assign(nq, -1);
  r->best_distance.assign(nq, kMax);
  r->second_distance.assign(nq, kMax);
  r->best_for_train.assign(kMutual ? nt : 0, -1);
  std::vector<int> train_best(kMutual ? nt : 0, kMax);
  std::vector<uint64_t> words(static_cast<size_t>(nt) * 4);
  for (int j = 0; j < nt; ++j) std::memcpy(&words[4 * static_cast<size_t>(j)], train.ptr(j), 32);
  auto distance = [](const uint64_t* a, const uint64_t* b) {
    if constexpr (kHardware) {
      return __builtin_popcountll(a[0] ^ b[0]) + __builtin_popcountll(a[1] ^ b[1]) +
             __builtin_popcountll(a[2] ^ b[2]) + __builtin_popcountll(a[3] ^ b[3]);
    } else {
      return std::popcount(a[0] ^ b[0]) + std::popcount(a[1] ^ b[1]) + std::popcount(a[2] ^ b[2]) +
             std::popcount(a[3] ^ b[3]);
    }
  };
  for (int i = 0; i < nq; ++i) {
    uint64_t a[4];
    std::memcpy(a, query.ptr<uint8_t>(i), 32);
    int b1 = kMax, b2 = kMax, bi = -1;
    const uint64_t* b = words.data();
    for (int j = 0; j < nt; ++j, b += 4) {
      const int d = distance(a, b);
      if (d < b2) {
        if (d < b1) {
          b2 = b1;
          b1 = d;
          bi = j;
        } else {
          b2 = d;
        }
      }
      if constexpr (kMutual) {
        if (d < train_best[j]) {
          train_best[j] = d;
          r->best_for_train[j] = i;
        }
      }
    }
    r->best[i] = bi;
    r->best_distance[i] = b1;
    r->second_distance[i] = b2;
  }
}

__attribute__((target("popcnt"))) void KnnHardware(const cv::Mat& q, const cv::Mat& t, bool mutual,
                                                   KnnResult* r) {
  if (mutual) {
    KnnLoop<true, true>(q, t, r);
  } else {
    KnnLoop<true, false>(q, t, r);
  }
}

#if defined(__x86_64__)
// KnnLoop<true, false> with AVX-512 VPOPCNTDQ: the train descriptors transposed in blocks of 8
// (part p of the 8 side by side), 8 distances per instruction, and the nearest two kept per
// lane (lane l sees trains l, l + 8, ...; ties to the earlier one, as in KnnLoop). The lanes are
// then merged: the best is the least distance, ties to the lower train index; the second is the
// least of every lane's second and the other lanes' best, i.e. the second smallest distance, as
// KnnLoop's. So the results are KnnLoop's, exactly.
__attribute__((target("avx512f,avx512vpopcntdq"))) void KnnAvx512(const cv::Mat& query,
                                                                  const cv::Mat& train,
                                                                  KnnResult* r) {
  constexpr int kMax = 1 << 20;
  const int nq = query.rows, nt = train.rows;
  r->best.assign(nq, -1);
  r->best_distance.assign(nq, kMax);
  r->second_distance.assign(nq, kMax);
  r->best_for_train.clear();
  if (nt == 0) return;
  const int blocks = (nt + 7) / 8;
  std::vector<uint64_t> words(static_cast<size_t>(blocks) * 32, 0);
  for (int j = 0; j < nt; ++j) {
    uint64_t parts[4];
    std::memcpy(parts, train.ptr(j), 32);
    for (int p = 0; p < 4; ++p) words[static_cast<size_t>(j / 8) * 32 + 8 * p + j % 8] = parts[p];
  }
  // Lanes past the last train never win: their distance is forced to kMax.
  const __mmask8 last_valid = static_cast<__mmask8>((1u << (nt - 8 * (blocks - 1))) - 1);
  const __m512i max = _mm512_set1_epi64(kMax);
  const __m512i lane = _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0);
  const __m512i eight = _mm512_set1_epi64(8);
  alignas(64) int64_t b1[8], b2[8], i1[8];
  for (int i = 0; i < nq; ++i) {
    uint64_t qp[4];
    std::memcpy(qp, query.ptr<uint8_t>(i), 32);
    const __m512i q0 = _mm512_set1_epi64(static_cast<int64_t>(qp[0]));
    const __m512i q1 = _mm512_set1_epi64(static_cast<int64_t>(qp[1]));
    const __m512i q2 = _mm512_set1_epi64(static_cast<int64_t>(qp[2]));
    const __m512i q3 = _mm512_set1_epi64(static_cast<int64_t>(qp[3]));
    __m512i best = max, second = max, index = _mm512_set1_epi64(-1), at = lane;
    const uint64_t* w = words.data();
    for (int b = 0; b < blocks; ++b, w += 32) {
      __m512i d = _mm512_add_epi64(
          _mm512_add_epi64(_mm512_popcnt_epi64(_mm512_xor_si512(_mm512_loadu_si512(w), q0)),
                           _mm512_popcnt_epi64(_mm512_xor_si512(_mm512_loadu_si512(w + 8), q1))),
          _mm512_add_epi64(_mm512_popcnt_epi64(_mm512_xor_si512(_mm512_loadu_si512(w + 16), q2)),
                           _mm512_popcnt_epi64(_mm512_xor_si512(_mm512_loadu_si512(w + 24), q3))));
      if (b == blocks - 1) d = _mm512_mask_blend_epi64(last_valid, max, d);
      const __mmask8 nearer = _mm512_cmplt_epi64_mask(d, best);
      // The masked forms with every lane set: GCC 12's plain min/max pass an undefined source
      // vector that -Wmaybe-uninitialized reports.
      second = _mm512_mask_min_epi64(second, 0xff, second, _mm512_mask_max_epi64(d, 0xff, best, d));
      best = _mm512_mask_min_epi64(best, 0xff, best, d);
      index = _mm512_mask_blend_epi64(nearer, index, at);
      at = _mm512_add_epi64(at, eight);
    }
    _mm512_store_si512(b1, best);
    _mm512_store_si512(b2, second);
    _mm512_store_si512(i1, index);
    int win = 0;
    for (int l = 1; l < 8; ++l) {
      if (b1[l] < b1[win] || (b1[l] == b1[win] && i1[l] >= 0 && (i1[win] < 0 || i1[l] < i1[win]))) {
        win = l;
      }
    }
    int64_t s = b2[win];
    for (int l = 0; l < 8; ++l) {
      if (l != win) s = std::min(s, std::min(b1[l], b2[l]));
    }
    if (b1[win] < kMax) {
      r->best[i] = static_cast<int>(i1[win]);
      r->best_distance[i] = static_cast<int>(b1[win]);
    }
    r->second_distance[i] = static_cast<int>(std::min<int64_t>(s, kMax));
  }
}
#endif

KnnResult MatchKnn(const cv::Mat& query, const cv::Mat& train, bool mutual) {
  KnnResult r;
#if defined(__x86_64__)
  static const bool vector =
      __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vpopcntdq");
  if (vector && !mutual) {
    KnnAvx512(query, train, &r);
    return r;
  }
#endif
  static const bool hardware = __builtin_cpu_supports("popcnt");
  if (hardware) {
    KnnHardware(query, train, mutual, &r);
  } else if (mutual) {
    KnnLoop<false, true>(query, train, &r);
  } else {
    KnnLoop<false, false>(query, train, &r);
  }
  return r;
}

double PolygonArea(const std::array<cv::Point2f, 4>& q) {
  double a = 0.0;
  for (int i = 0; i < 4; ++i) {
    const cv::Point2f& p = q[i];
    const cv::Point2f& n = q[(i + 1) % 4];
    a += static_cast<double>(p.x) * n.y - static_cast<double>(n.x) * p.y;
  }
  return 0.5 * a;  // positive for clockwise corners in image coordinates (y down)
}

double Length(const cv::Point2f& a, const cv::Point2f& b) { return cv::norm(a - b); }

// Area of the projected outline inside the image rectangle.
double AreaInside(const std::array<cv::Point2f, 4>& q, const cv::Size& size) {
  std::vector<cv::Point2f> quad(q.begin(), q.end());
  if (PolygonArea(q) < 0) std::reverse(quad.begin(), quad.end());
  const std::vector<cv::Point2f> image = {{-0.5f, -0.5f},
                                          {size.width - 0.5f, -0.5f},
                                          {size.width - 0.5f, size.height - 0.5f},
                                          {-0.5f, size.height - 0.5f}};
  std::vector<cv::Point2f> inter;
  return cv::intersectConvexConvex(quad, image, inter, true);
}

std::string Fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

}  // namespace

bool ProjectOutline(const cv::Matx33d& h, const std::array<cv::Point2f, 4>& outline,
                    std::array<cv::Point2f, 4>* projected) {
  for (int i = 0; i < 4; ++i) {
    const cv::Vec3d p = h * cv::Vec3d(outline[i].x, outline[i].y, 1.0);
    if (!(p[2] > 1e-9) || !std::isfinite(p[0]) || !std::isfinite(p[1])) return false;
    (*projected)[i] = cv::Point2f(static_cast<float>(p[0] / p[2]), static_cast<float>(p[1] / p[2]));
  }
  return true;
}

std::optional<Detection> DetectView(const objectdb::View& view, const SceneFeatures& scene,
                                    const DetectorOptions& options, std::string* why_not) {
  auto reject = [&](const std::string& reason) -> std::optional<Detection> {
    if (why_not != nullptr) *why_not = reason;
    return std::nullopt;
  };
  if (view.keypoints.empty() || scene.keypoints.empty()) return reject("no keypoints");
  // Nearest and second-nearest scene descriptor of every reference descriptor, then the ratio
  // test (and the mutual check when asked).
  const KnnResult knn = MatchKnn(view.descriptors, scene.descriptors, options.cross_check);
  // One match per scene keypoint: the closest (reference keypoints of several levels may pick
  // the same scene keypoint). Ties go to the lower reference index.
  struct Pair {
    int ref;
    int distance;
  };
  std::map<int, Pair> by_scene;
  for (int q = 0; q < view.descriptors.rows; ++q) {
    const int t = knn.best[q];
    if (t < 0 || knn.best_distance[q] > options.max_distance) continue;
    if (!(knn.best_distance[q] < options.ratio * knn.second_distance[q])) continue;
    if (options.cross_check && knn.best_for_train[t] != q) continue;
    auto [it, inserted] = by_scene.emplace(t, Pair{q, knn.best_distance[q]});
    if (!inserted && knn.best_distance[q] < it->second.distance)
      it->second = {q, knn.best_distance[q]};
  }
  std::vector<cv::Point2f> ref_points, scene_points;
  // Localisation scale of each match: ORB finds keypoints on a pyramid, a keypoint of a level
  // shrunk by f is located to about f pixels (size = 31 f).
  std::vector<float> sigma;
  for (const auto& [t, m] : by_scene) {
    ref_points.push_back(view.keypoints[m.ref].pt);
    scene_points.push_back(scene.keypoints[t].pt);
    sigma.push_back(scene.keypoints[t].size / 31.0f);
  }
  Detection d;
  d.matches = static_cast<int>(ref_points.size());
  if (d.matches < std::max(options.min_inliers, 4)) {
    return reject(std::to_string(d.matches) + " matches, fewer than " +
                  std::to_string(std::max(options.min_inliers, 4)));
  }
  std::vector<uint8_t> mask;
  const int method = options.method == HomographyMethod::kMagsac ? cv::USAC_MAGSAC : cv::RANSAC;
  cv::Mat h = cv::findHomography(ref_points, scene_points, method, options.ransac_threshold_px,
                                 mask, options.ransac_iterations, 0.999);
  if (h.empty()) return reject("no homography");
  d.scene_from_reference = cv::Matx33d(h);
  // Refinement: least squares (with OpenCV's Levenberg-Marquardt polish) on the matches within
  // the threshold of the current estimate, repeated while the inlier set changes.
  const double threshold_sq = options.ransac_threshold_px * options.ransac_threshold_px;
  auto inliers_of = [&](const cv::Matx33d& hom) {
    std::vector<uint8_t> in(ref_points.size(), 0);
    for (size_t i = 0; i < ref_points.size(); ++i) {
      const cv::Vec3d p = hom * cv::Vec3d(ref_points[i].x, ref_points[i].y, 1);
      if (!(p[2] > 1e-9)) continue;
      const double ex = p[0] / p[2] - scene_points[i].x, ey = p[1] / p[2] - scene_points[i].y;
      in[i] = ex * ex + ey * ey <= threshold_sq ? 1 : 0;
    }
    return in;
  };
  for (int iteration = 0; iteration < options.refine_iterations; ++iteration) {
    std::vector<uint8_t> next = inliers_of(d.scene_from_reference);
    if (iteration > 0 && next == mask) break;
    mask = std::move(next);
    std::vector<cv::Point2f> r_in, s_in, r_fine, s_fine;
    for (size_t i = 0; i < mask.size(); ++i) {
      if (!mask[i]) continue;
      r_in.push_back(ref_points[i]);
      s_in.push_back(scene_points[i]);
      if (sigma[i] <= options.fine_sigma) {
        r_fine.push_back(ref_points[i]);
        s_fine.push_back(scene_points[i]);
      }
    }
    // Fit to the finely located inliers alone when there are enough of them, spread widely.
    if (static_cast<int>(r_fine.size()) >= options.min_fine_inliers) {
      std::vector<cv::Point2f> hull;
      cv::convexHull(r_fine, hull);
      std::vector<cv::Point2f> all_hull;
      cv::convexHull(r_in, all_hull);
      if (cv::contourArea(hull) >= 0.5 * cv::contourArea(all_hull)) {
        r_in = std::move(r_fine);
        s_in = std::move(s_fine);
      }
    }
    if (r_in.size() < 8) break;
    const cv::Mat refined = cv::findHomography(r_in, s_in, 0);
    if (refined.empty()) break;
    d.scene_from_reference = cv::Matx33d(refined);
  }
  if (options.refine_iterations > 0) mask = inliers_of(d.scene_from_reference);
  std::vector<cv::Point2f> ref_inliers;
  double sq = 0.0;
  for (size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) continue;  // the inliers of the final estimate
    ref_inliers.push_back(ref_points[i]);
    d.scene_inliers.push_back(scene_points[i]);
    const cv::Vec3d p = d.scene_from_reference * cv::Vec3d(ref_points[i].x, ref_points[i].y, 1);
    const cv::Point2f e =
        cv::Point2f(static_cast<float>(p[0] / p[2]), static_cast<float>(p[1] / p[2])) -
        scene_points[i];
    sq += e.dot(e);
  }
  d.inliers = static_cast<int>(ref_inliers.size());
  d.rms_px = d.inliers > 0 ? std::sqrt(sq / d.inliers) : 0.0;
  if (d.inliers < options.min_inliers) {
    return reject(std::to_string(d.inliers) + " inliers of " + std::to_string(d.matches) +
                  " matches, fewer than " + std::to_string(options.min_inliers));
  }
  // Sanity checks of the projected outline.
  if (!ProjectOutline(d.scene_from_reference, view.outline, &d.outline)) {
    return reject("outline maps beyond the horizon");
  }
  const double ref_area = PolygonArea(view.outline);
  const double area = PolygonArea(d.outline);
  if (ref_area <= 0.0) return reject("reference outline is degenerate");
  if (!(area > 0.0)) return reject("projected outline is mirrored or degenerate");
  std::vector<cv::Point2f> quad(d.outline.begin(), d.outline.end());
  if (!cv::isContourConvex(quad)) return reject("projected outline is not convex");
  if (area < options.min_area_px) return reject("projected area " + Fmt(area) + " px² too small");
  const double scale = std::sqrt(area / ref_area);
  if (scale < options.min_scale || scale > options.max_scale) {
    return reject("implausible scale " + Fmt(scale));
  }
  for (int i = 0; i < 4; ++i) {
    const cv::Point2f& p = d.outline[(i + 3) % 4];
    const cv::Point2f& c = d.outline[i];
    const cv::Point2f& n = d.outline[(i + 1) % 4];
    const double cosine = (p - c).dot(n - c) / (Length(p, c) * Length(n, c));
    const double angle = std::acos(std::clamp(cosine, -1.0, 1.0)) * 180.0 / M_PI;
    if (angle < options.min_corner_angle_deg || angle > 180.0 - options.min_corner_angle_deg) {
      return reject("corner angle " + Fmt(angle) + " deg");
    }
  }
  const double top = Length(d.outline[0], d.outline[1]),
               bottom = Length(d.outline[3], d.outline[2]);
  const double left = Length(d.outline[0], d.outline[3]),
               right = Length(d.outline[1], d.outline[2]);
  if (std::max(top, bottom) > options.max_side_ratio * std::min(top, bottom) ||
      std::max(left, right) > options.max_side_ratio * std::min(left, right)) {
    return reject("opposite sides differ too much");
  }
  const double ref_aspect =
      Length(view.outline[0], view.outline[1]) / Length(view.outline[0], view.outline[3]);
  const double aspect = (top + bottom) / (left + right);
  const double change = aspect / ref_aspect;
  if (change > options.max_aspect_change || change < 1.0 / options.max_aspect_change) {
    return reject("aspect ratio changes by " + Fmt(change));
  }
  std::vector<cv::Point2f> hull;
  cv::convexHull(ref_inliers, hull);
  d.inlier_spread = hull.size() >= 3 ? cv::contourArea(hull) / ref_area : 0.0;
  if (d.inlier_spread < options.min_inlier_spread) {
    return reject("inliers cover " + Fmt(d.inlier_spread) + " of the object");
  }
  if (AreaInside(d.outline, scene.image_size) < options.min_inside_fraction * area) {
    return reject("outline mostly outside the image");
  }
  return d;
}

std::vector<SceneFeatures> ComputeScenes(const cv::Mat& image, const DetectorOptions& options) {
  std::vector<SceneFeatures> scenes = {ComputeSceneFeatures(image, options.scene)};
  for (const double upsample : options.extra_upsample) {
    SceneFeatureOptions o = options.scene;
    o.upsample = upsample;
    scenes.push_back(ComputeSceneFeatures(image, o));
  }
  return scenes;
}

std::optional<Detection> DetectViewAtScales(const objectdb::View& view,
                                            const std::vector<SceneFeatures>& scenes,
                                            const DetectorOptions& options, std::string* why_not) {
  std::optional<Detection> best;
  for (size_t i = 0; i < scenes.size(); ++i) {
    std::string why;
    std::optional<Detection> d = DetectView(view, scenes[i], options, &why);
    if (i == 0 && why_not != nullptr) *why_not = why;
    if (d && (!best || d->inliers > best->inliers)) best = std::move(d);
  }
  return best;
}

std::vector<Detection> DetectObjects(const objectdb::Database& database,
                                     const std::vector<SceneFeatures>& scenes,
                                     const DetectorOptions& options) {
  std::vector<Detection> out;
  for (size_t o = 0; o < database.objects.size(); ++o) {
    std::optional<Detection> best;
    const objectdb::Object& object = database.objects[o];
    for (size_t v = 0; v < object.views.size(); ++v) {
      std::optional<Detection> d = DetectViewAtScales(object.views[v], scenes, options);
      if (d && (!best || d->inliers > best->inliers)) {
        d->object = static_cast<int>(o);
        d->view = static_cast<int>(v);
        best = std::move(d);
      }
    }
    if (best) out.push_back(std::move(*best));
  }
  return out;
}

std::vector<Detection> DetectObjects(const objectdb::Database& database, const SceneFeatures& scene,
                                     const DetectorOptions& options) {
  return DetectObjects(database, std::vector<SceneFeatures>{scene}, options);
}

std::vector<Detection> DetectObjects(const objectdb::Database& database, const cv::Mat& image,
                                     const DetectorOptions& options) {
  return DetectObjects(database, ComputeScenes(image, options), options);
}

}  // namespace strata::label

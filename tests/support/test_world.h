#pragma once
// Test helper (header-only): a 2D world of wall segments, a laser simulated in it, trajectories
// and noisy odometry, and a strata log of them, for the unit and end-to-end tests of match,
// loopclose and rasterize.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "formats/log/log.h"
#include "types/pose2.h"

namespace strata::scan_matching::testworld {

struct Segment {
  Eigen::Vector2d a, b;
};
using World = std::vector<Segment>;

inline void AddBox(World& w, double x0, double y0, double x1, double y1) {
  w.push_back({{x0, y0}, {x1, y0}});
  w.push_back({{x1, y0}, {x1, y1}});
  w.push_back({{x1, y1}, {x0, y1}});
  w.push_back({{x0, y1}, {x0, y0}});
}

// A 2.4 m wide corridor around a 16 m x 8 m block, with pillars and door recesses so that
// most places are not degenerate.
inline World LoopWorld() {
  World w;
  AddBox(w, -2.4, -2.4, 18.4, 10.4);  // outer walls
  AddBox(w, 0, 0, 16, 8);             // inner block
  AddBox(w, 4, -2.4, 4.4, -2.0);      // pillars and recesses along the corridor
  AddBox(w, 9, 8, 9.6, 8.3);
  AddBox(w, 12.5, -2.4, 13.3, -1.9);
  AddBox(w, 18.0, 3.0, 18.4, 4.2);
  AddBox(w, -2.4, 5.5, -1.9, 6.1);
  AddBox(w, 6.5, 10.0, 7.3, 10.4);
  AddBox(w, 16.0, 6.0, 16.5, 6.4);
  AddBox(w, 2.0, 8.0, 2.3, 8.5);
  return w;
}

inline log::LaserCalibration Laser() {
  log::LaserCalibration c;
  c.base_from_laser = {0.1, 0.0, 0.0};
  c.mount_height_m = 0.3;
  c.beam_count = 361;
  c.angle_min_rad = -std::numbers::pi / 2;
  c.angle_increment_rad = std::numbers::pi / 360;
  c.range_min_m = 0.05;
  c.range_max_m = 30.0;
  return c;
}

inline std::vector<float> Simulate(const World& world, const log::LaserCalibration& c,
                                   const Pose2& map_from_base, std::mt19937* noise = nullptr,
                                   double sigma_m = 0.0) {
  std::vector<float> ranges(c.beam_count, std::numeric_limits<float>::infinity());
  const Pose2 laser = map_from_base * c.base_from_laser;
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int i = 0; i < c.beam_count; ++i) {
    const double a = laser.yaw + c.angle_min_rad + c.angle_increment_rad * i;
    const Eigen::Vector2d d(std::cos(a), std::sin(a));
    const Eigen::Vector2d o = laser.translation();
    double best = 1e9;
    for (const Segment& s : world) {
      const Eigen::Vector2d e = s.b - s.a;
      const double den = -d.x() * e.y() + d.y() * e.x();
      if (std::abs(den) < 1e-12) continue;
      const Eigen::Vector2d w = s.a - o;
      const double t = (-w.x() * e.y() + w.y() * e.x()) / den;
      const double u = (d.x() * w.y() - d.y() * w.x()) / den;
      if (t > 0 && u >= 0 && u <= 1) best = std::min(best, t);
    }
    if (noise != nullptr && best < 1e8) best += sigma_m * gauss(*noise);
    if (best < c.range_max_m) ranges[i] = static_cast<float>(best);
  }
  return ranges;
}

// Drives around the corridor loop `laps` times at `step_m` per scan (corners turned in place
// in 0.1 rad steps), starting at (-1.2, -1.2) heading +x.
inline std::vector<Pose2> LoopTrajectory(double laps, double step_m) {
  std::vector<Pose2> poses;
  const Eigen::Vector2d corners[4] = {{17.2, -1.2}, {17.2, 9.2}, {-1.2, 9.2}, {-1.2, -1.2}};
  Pose2 p{-1.2, -1.2, 0.0};
  poses.push_back(p);
  const int legs = static_cast<int>(std::round(laps * 4));
  for (int leg = 0; leg < legs; ++leg) {
    const Eigen::Vector2d target = corners[leg % 4];
    while ((target - p.translation()).norm() > step_m) {
      const Eigen::Vector2d dir = (target - p.translation()).normalized();
      p.x += step_m * dir.x();
      p.y += step_m * dir.y();
      poses.push_back(p);
    }
    p.x = target.x();
    p.y = target.y();
    const double goal_yaw = NormalizeAngle(p.yaw + std::numbers::pi / 2);
    for (int k = 0; k < 15; ++k) {
      p.yaw = NormalizeAngle(p.yaw + std::numbers::pi / 30);
      poses.push_back(p);
    }
    p.yaw = goal_yaw;
  }
  return poses;
}

// Odometry from true increments with seeded noise: sigma per metre / per radian plus a scale
// and heading bias, like the importer's synthetic odometry.
inline std::vector<Pose2> NoisyOdometry(const std::vector<Pose2>& truth, uint32_t seed,
                                        double trans_per_m = 0.03, double rot_per_rad = 0.03,
                                        double scale_bias = 0.01, double yaw_bias_per_m = 0.004) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<Pose2> odom;
  Pose2 o{};
  odom.push_back(o);
  for (size_t i = 1; i < truth.size(); ++i) {
    const Pose2 d = Between(truth[i - 1], truth[i]);
    const double dist = std::hypot(d.x, d.y);
    Pose2 n = d;
    n.x = d.x * (1 + scale_bias) + trans_per_m * std::sqrt(dist) * 0.1 * gauss(rng) + 0.0;
    n.y = d.y * (1 + scale_bias) + trans_per_m * std::sqrt(dist) * 0.1 * gauss(rng);
    n.yaw = d.yaw + rot_per_rad * std::abs(d.yaw) * gauss(rng) + yaw_bias_per_m * dist;
    o = o * n;
    odom.push_back(o);
  }
  return odom;
}

// A simulated laser log: the true poses, a scan at each (range noise of sigma_m drawn from
// `seed`; none when sigma_m is 0) and the given odometry, stamped first_stamp + 0.1 s × index.
struct LaserLog {
  std::vector<Pose2> truth;
  std::vector<log::LaserScan> scans;
  std::vector<log::OdometrySample> odometry;
};

inline LaserLog SimulateLaserLog(const World& world, const log::LaserCalibration& laser,
                                 const std::vector<Pose2>& truth,
                                 const std::vector<Pose2>& odometry, double first_stamp,
                                 uint32_t seed, double sigma_m) {
  LaserLog s;
  s.truth = truth;
  std::mt19937 rng(seed);
  for (size_t i = 0; i < truth.size(); ++i) {
    const double stamp = first_stamp + 0.1 * i;
    s.scans.push_back(
        {stamp, Simulate(world, laser, truth[i], sigma_m > 0.0 ? &rng : nullptr, sigma_m)});
    s.odometry.push_back({stamp, odometry[i]});
  }
  return s;
}

// Writes `s` as a strata log folder (formats/log) with the laser and the odometry.
inline void WriteLaserLog(const std::filesystem::path& dir, const LaserLog& s,
                          const log::LaserCalibration& laser = Laser()) {
  log::LogInfo info;
  info.name = "loop";
  info.source = "test";
  info.laser = laser;
  info.has_odometry = true;
  log::LogWriter w(dir, info);
  for (const log::OdometrySample& o : s.odometry) w.AddOdometry(o);
  for (const log::LaserScan& scan : s.scans) w.AddScan(scan);
  w.Finish();
}

}  // namespace strata::scan_matching::testworld

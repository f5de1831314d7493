#pragma once
// The simulator's world description, "strata.world" version 1 (spec: stages/sim/README.md).
// Everything is in the world ("map") frame: x east, y north, z up, metres, angles in the JSON in
// degrees (converted to radians here). Parsing is strict: a misspelt or unknown key, a missing
// required field or a value out of range is an Error naming the file and the JSON pointer.
#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "types/pose2.h"

namespace strata::sim {

inline constexpr const char* kWorldFormat = "strata.world";
inline constexpr int kWorldVersion = 1;
// A route file (strata-sim --route): another drive through a world, {"format":
// "strata.sim_route", "version": 1, "world": <the world's name>, "route": {start, waypoints}}.
inline constexpr const char* kRouteFormat = "strata.sim_route";
inline constexpr int kRouteVersion = 1;
// A moves file (strata-sim --moves): the same world with some furniture and objects elsewhere, as
// a second session sees it after the room was rearranged. {"format": "strata.sim_moves",
// "version": 1, "world": <the world's name>, "moves": [{"furniture" or "object": name, "center":
// [x, y], "yaw_deg": d}]}.
inline constexpr const char* kMovesFormat = "strata.sim_moves";
inline constexpr int kMovesVersion = 1;

// A procedural texture (stages/sim/texture.h draws it); colours are RGB 0..255.
struct TextureSpec {
  std::string pattern;  // "tiles", "bricks", "wallpaper", "wood", "speckle", "plain"
  std::array<int, 3> color{200, 200, 200};  // base colour
  std::array<int, 3> accent{90, 90, 90};    // second colour (grout, stripes, prints)
  double texels_per_m = 200.0;              // texture resolution on the surface
  double repeat_m = 4.0;                    // the pattern repeats every repeat_m horizontally
  double repeat_v_m = 0.0;                  // and every repeat_v_m vertically (0 = repeat_m)
  std::vector<std::string> labels;          // text printed on the texture (signs, room names)
};

struct Wall {
  std::vector<Eigen::Vector2d> points;  // polyline vertices
  bool closed = false;                  // last vertex joins the first
  double thickness_m = 0.1;
  double height_m = 2.5;
  std::string texture;  // name in World::textures
};

// A gap cut into every wall segment it lies on, with a lintel above `height_m`.
struct Door {
  std::string name;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double width_m = 0.9;
  double height_m = 2.0;
};

struct Room {
  std::string name;
  std::vector<Eigen::Vector2d> polygon;
};

// A box standing on the floor, or a table: four legs and a top (a 2D laser below the top sees
// only the legs).
struct Furniture {
  std::string name;
  std::string type = "box";  // "box" or "table"
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double yaw_rad = 0.0;
  Eigen::Vector3d size_m{1.0, 1.0, 1.0};  // x, y extents in the furniture's frame; height
  double top_thickness_m = 0.04;          // tables only
  double leg_width_m = 0.05;              // tables only
  std::string texture;
};

// A named object (the semantic markers' ground truth): a box whose four vertical faces carry
// the object's own printed pattern (its reference image in the object database).
struct Object {
  std::string name;                  // display name, e.g. "Fox robot"
  std::vector<std::string> aliases;  // spoken forms, e.g. "fox", "the fox"
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double base_z_m = 0.0;  // height of the bottom face (0 = on the floor)
  double yaw_rad = 0.0;
  Eigen::Vector3d size_m{0.5, 0.5, 0.5};
  std::string style = "circles";  // pattern family: circles, stripes, grid, waves, stars
  std::array<int, 3> color{200, 60, 40};
  std::string text;  // printed on the face (default: the name in capitals)

  Eigen::Vector3d Centroid() const { return {center.x(), center.y(), base_z_m + 0.5 * size_m.z()}; }
};

struct Waypoint {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  double turn_rad = 0.0;  // signed turn in place once reached (2*pi = full turn, CCW positive)
  bool stop = false;      // come to rest here (implied by a turn and by the last waypoint)
};

struct MotionLimits {
  double max_speed_mps = 0.6;
  double max_yaw_rate_radps = 0.8;
  double max_accel_mps2 = 0.4;
  double max_yaw_accel_radps2 = 0.8;
  double waypoint_radius_m = 0.5;    // a pass-through waypoint counts as reached within this
  double turn_yaw_rate_radps = 0.6;  // yaw rate of turns in place
};

struct LaserSpec {
  Pose2 base_from_laser{0.25, 0.0, 0.0};
  double height_m = 0.3;  // scan plane above the floor
  double rate_hz = 10.0;
  int beam_count = 682;  // URG-04LX: 682 beams at 360/1024 deg
  double angle_min_rad = -340 * 2 * 3.14159265358979323846 / 1024;
  double angle_increment_rad = 2 * 3.14159265358979323846 / 1024;
  double range_min_m = 0.02;
  double range_max_m = 5.6;
  double range_sigma_fraction = 0.01;  // sigma = max(sigma_min, fraction * range)
  double range_sigma_min_m = 0.01;
  double range_quantum_m = 0.001;  // readings are integer millimetres
};

struct CameraSpec {
  double rate_hz = 5.0;  // keyframe rate (a Kinect streams 30 Hz)
  int width = 640;
  int height = 480;
  double fx = 525.0, fy = 525.0, cx = 319.5, cy = 239.5;
  double depth_scale = 1000.0;                                         // PNG units per metre
  Eigen::Isometry3d base_from_camera = Eigen::Isometry3d::Identity();  // optical frame
  double depth_min_m = 0.5;
  double depth_max_m = 4.5;             // no depth beyond
  double depth_dropout_start_m = 4.0;   // dropout probability ramps from 0 here to 1 at max
  double depth_sigma_coeff = 1.425e-3;  // sigma_z = coeff * z^2 (Khoshelham & Elberink 2012)
  double disparity_focal_px = 580.0;    // IR camera focal length for quantisation
  double disparity_baseline_m = 0.075;  // projector-camera baseline
  double disparity_subpixel = 8.0;      // disparity steps per pixel
  double grazing_angle_rad = 75.0 * 3.14159265358979323846 / 180;  // no depth beyond this incidence
  double color_noise_sigma = 1.5;  // per-channel Gaussian noise, 8-bit units
};

// Wheel odometry noise per 50 Hz increment. Variances grow linearly with the distance and the
// rotation travelled (standard deviations with their square roots), plus systematic biases.
struct OdometrySpec {
  double rate_hz = 50.0;
  double translation_sigma_per_sqrt_m = 0.02;  // longitudinal sigma after 1 m
  double lateral_sigma_per_sqrt_m = 0.005;     // sideways slip sigma after 1 m
  double rotation_sigma_per_sqrt_rad = 0.03;   // yaw sigma after turning 1 rad
  double rotation_sigma_per_sqrt_m = 0.01;     // yaw sigma after driving 1 m
  double translation_scale_bias = 0.01;        // distance reads 1 % long
  double yaw_bias_rad_per_m = 0.004;           // unequal wheel radii
};

struct World {
  std::string name;
  double ceiling_height_m = 2.5;  // 0 = no ceiling
  std::string floor_texture;
  std::string ceiling_texture;
  std::map<std::string, TextureSpec> textures;
  std::vector<Wall> walls;
  std::vector<Door> doors;
  std::vector<Room> rooms;
  std::vector<Furniture> furniture;
  std::vector<Object> objects;
  Pose2 start;
  std::vector<Waypoint> route;
  MotionLimits motion;
  LaserSpec laser;
  CameraSpec camera;
  OdometrySpec odometry;
  double max_duration_s = 600.0;  // the route is cut here
};

// Parses and checks a world; `file` names it in errors.
World ParseWorld(const nlohmann::ordered_json& json, const std::filesystem::path& file);
World LoadWorld(const std::filesystem::path& path);
// Reads a route file for `world` (its "world" must be world->name) and replaces the world's start
// and route with it; returns the file's route object (for the truth's copy of the world).
nlohmann::ordered_json LoadRoute(const std::filesystem::path& path, World* world);

// One entry of a moves file, as applied: which item of World::furniture or World::objects (its
// index, the same as in the world file's array) and where it stands now.
struct Move {
  bool furniture = true;  // else an object
  size_t index = 0;       // into World::furniture or World::objects (and the file's array)
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double yaw_rad = 0.0;
};
// Reads a moves file for `world` (its "world" must be world->name), moves each named item (a
// name must match exactly one piece of furniture or object, and each item moves at most once)
// and returns the moves.
std::vector<Move> LoadMoves(const std::filesystem::path& path, World* world);
// The moves written into a world file's JSON (the truth's copy of the world as simulated).
void ApplyMoves(const std::vector<Move>& moves, nlohmann::ordered_json* world_json);

// base_from_camera (optical frame: z forward, x right, y down) of a camera mounted at (x, y, z)
// in the base frame looking along base x rotated by yaw (left positive), pitch (down positive)
// and roll.
Eigen::Isometry3d CameraMount(double x, double y, double z, double yaw_rad, double pitch_rad,
                              double roll_rad);

}  // namespace strata::sim

#include "stages/sim/world.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <set>

#include "common/error.h"
#include "common/manifest.h"

namespace strata::sim {
namespace fs = std::filesystem;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Strict access to one JSON object: every key read is marked, Done() refuses the rest, so a
// misspelt key fails the run instead of silently taking a default.
class Fields {
 public:
  Fields(const Json& json, const fs::path& file, std::string where)
      : json_(json), file_(file), where_(std::move(where)) {
    if (!json.is_object()) Fail("", "must be an object");
  }

  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    const std::string pointer = where_ + (key.empty() ? "" : "/" + key);
    throw ErrorInFile(file_, (pointer.empty() ? std::string("/") : pointer) + ": " + what);
  }
  std::string Where(const std::string& key) const { return where_ + "/" + key; }

  const Json* Get(const std::string& key) {
    used_.insert(key);
    auto it = json_.find(key);
    return it == json_.end() ? nullptr : &*it;
  }
  const Json& Required(const std::string& key) {
    const Json* v = Get(key);
    if (v == nullptr) Fail(key, "required field missing");
    return *v;
  }

  double Number(const std::string& key, double fallback, double min, double max) {
    const Json* v = Get(key);
    if (v == nullptr) return fallback;
    return CheckNumber(key, *v, min, max);
  }
  double RequiredNumber(const std::string& key, double min, double max) {
    return CheckNumber(key, Required(key), min, max);
  }
  int Integer(const std::string& key, int fallback, int min, int max) {
    const Json* v = Get(key);
    if (v == nullptr) return fallback;
    if (!v->is_number_integer()) Fail(key, "expected an integer");
    const int64_t i = v->get<int64_t>();
    if (i < min || i > max) {
      Fail(key, "expected an integer in [" + std::to_string(min) + ", " + std::to_string(max) +
                    "], got " + std::to_string(i));
    }
    return static_cast<int>(i);
  }
  std::string String(const std::string& key, const std::string& fallback) {
    const Json* v = Get(key);
    if (v == nullptr) return fallback;
    if (!v->is_string()) Fail(key, "expected a string");
    return v->get<std::string>();
  }
  std::string RequiredString(const std::string& key) {
    const Json& v = Required(key);
    if (!v.is_string() || v.get<std::string>().empty()) Fail(key, "expected a non-empty string");
    return v.get<std::string>();
  }
  bool Bool(const std::string& key, bool fallback) {
    const Json* v = Get(key);
    if (v == nullptr) return fallback;
    if (!v->is_boolean()) Fail(key, "expected true or false");
    return v->get<bool>();
  }
  std::vector<double> Numbers(const std::string& key, const Json& v, size_t count, double min,
                              double max) {
    if (!v.is_array() || v.size() != count) {
      Fail(key, "expected an array of " + std::to_string(count) + " numbers");
    }
    std::vector<double> out;
    for (size_t i = 0; i < count; ++i) {
      out.push_back(CheckNumber(key + "/" + std::to_string(i), v[i], min, max));
    }
    return out;
  }
  Eigen::Vector2d Point(const std::string& key) {
    const auto p = Numbers(key, Required(key), 2, -1e4, 1e4);
    return {p[0], p[1]};
  }
  std::array<int, 3> Color(const std::string& key, std::array<int, 3> fallback) {
    const Json* v = Get(key);
    if (v == nullptr) return fallback;
    const auto c = Numbers(key, *v, 3, 0, 255);
    return {static_cast<int>(c[0]), static_cast<int>(c[1]), static_cast<int>(c[2])};
  }
  std::vector<Eigen::Vector2d> Polyline(const std::string& key, size_t min_points) {
    const Json& v = Required(key);
    if (!v.is_array() || v.size() < min_points) {
      Fail(key, "expected an array of at least " + std::to_string(min_points) + " [x, y] points");
    }
    std::vector<Eigen::Vector2d> out;
    for (size_t i = 0; i < v.size(); ++i) {
      const auto p = Numbers(key + "/" + std::to_string(i), v[i], 2, -1e4, 1e4);
      out.emplace_back(p[0], p[1]);
    }
    return out;
  }
  const Json& Array(const std::string& key, bool required) {
    static const Json kEmpty = Json::array();
    const Json* v = required ? &Required(key) : Get(key);
    if (v == nullptr) return kEmpty;
    if (!v->is_array()) Fail(key, "expected an array");
    return *v;
  }

  void Done() const {
    for (auto it = json_.begin(); it != json_.end(); ++it) {
      if (!used_.count(it.key())) Fail(it.key(), "unknown key");
    }
  }

 private:
  double CheckNumber(const std::string& key, const Json& v, double min, double max) const {
    if (!v.is_number()) Fail(key, "expected a number");
    const double d = v.get<double>();
    if (!std::isfinite(d) || d < min || d > max) {
      Fail(key,
           "expected a number in [" + Format(min) + ", " + Format(max) + "], got " + Format(d));
    }
    return d;
  }
  static std::string Format(double d) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", d);
    return buf;
  }

  const Json& json_;
  const fs::path& file_;
  std::string where_;
  std::set<std::string> used_;
};

TextureSpec ParseTexture(Fields f) {
  TextureSpec t;
  t.pattern = f.RequiredString("pattern");
  static const std::set<std::string> kPatterns = {"tiles", "bricks",  "wallpaper",
                                                  "wood",  "speckle", "plain"};
  if (!kPatterns.count(t.pattern)) {
    f.Fail("pattern", "expected one of tiles, bricks, wallpaper, wood, speckle, plain; got \"" +
                          t.pattern + "\"");
  }
  t.color = f.Color("color", t.color);
  t.accent = f.Color("accent", t.accent);
  t.texels_per_m = f.Number("texels_per_m", t.texels_per_m, 20, 1000);
  t.repeat_m = f.Number("repeat_m", t.repeat_m, 0.2, 20);
  t.repeat_v_m = f.Number("repeat_v_m", t.repeat_m, 0.2, 20);
  if (t.texels_per_m * std::max(t.repeat_m, t.repeat_v_m) > 4096) {
    f.Fail("repeat_m", "texels_per_m * repeat_m (and repeat_v_m) must stay <= 4096 texels");
  }
  const Json& labels = f.Array("labels", false);
  for (size_t i = 0; i < labels.size(); ++i) {
    if (!labels[i].is_string()) f.Fail("labels/" + std::to_string(i), "expected a string");
    t.labels.push_back(labels[i].get<std::string>());
  }
  f.Done();
  return t;
}

Pose2 ParsePose2(Fields f) {
  Pose2 p;
  p.x = f.Number("x", 0, -1e4, 1e4);
  p.y = f.Number("y", 0, -1e4, 1e4);
  p.yaw = f.Number("yaw_deg", 0, -360, 360) * kDeg;
  f.Done();
  return p;
}

void ParseLaser(Fields f, LaserSpec& l) {
  l.rate_hz = f.Number("rate_hz", l.rate_hz, 1, 100);
  l.beam_count = f.Integer("beam_count", l.beam_count, 2, 10000);
  l.angle_min_rad = f.Number("angle_min_deg", l.angle_min_rad / kDeg, -180, 180) * kDeg;
  l.angle_increment_rad =
      f.Number("angle_increment_deg", l.angle_increment_rad / kDeg, 0.01, 10) * kDeg;
  if (l.angle_min_rad + (l.beam_count - 1) * l.angle_increment_rad > std::numbers::pi + 1e-9) {
    f.Fail("beam_count", "the last beam passes +180 degrees");
  }
  l.range_min_m = f.Number("range_min_m", l.range_min_m, 0, 10);
  l.range_max_m = f.Number("range_max_m", l.range_max_m, 0.1, 100);
  if (l.range_max_m <= l.range_min_m) f.Fail("range_max_m", "must exceed range_min_m");
  l.range_sigma_fraction = f.Number("range_sigma_fraction", l.range_sigma_fraction, 0, 0.2);
  l.range_sigma_min_m = f.Number("range_sigma_min_m", l.range_sigma_min_m, 0, 1);
  l.range_quantum_m = f.Number("range_quantum_m", l.range_quantum_m, 0, 0.1);
  f.Done();
}

// The route object {start, waypoints} at `where` of `file` into w->start and w->route.
void ParseRoute(const Json& json, const fs::path& file, const std::string& where, World* w) {
  Fields route(json, file, where);
  w->start = ParsePose2(Fields(route.Required("start"), file, where + "/start"));
  const Json& wps = route.Array("waypoints", true);
  if (wps.empty()) route.Fail("waypoints", "expected at least one waypoint");
  w->route.clear();
  for (size_t i = 0; i < wps.size(); ++i) {
    Fields f(wps[i], file, where + "/waypoints/" + std::to_string(i));
    Waypoint p;
    p.position = {f.RequiredNumber("x", -1e4, 1e4), f.RequiredNumber("y", -1e4, 1e4)};
    p.turn_rad = f.Number("turn_deg", 0, -3600, 3600) * kDeg;
    p.stop = f.Bool("stop", false) || p.turn_rad != 0.0 || i + 1 == wps.size();
    f.Done();
    w->route.push_back(p);
  }
  route.Done();
}

}  // namespace

Eigen::Isometry3d CameraMount(double x, double y, double z, double yaw_rad, double pitch_rad,
                              double roll_rad) {
  // Columns: the optical axes (x right, y down, z forward) in a base frame that looks along +x.
  Eigen::Matrix3d base_from_optical;
  base_from_optical << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Eigen::Matrix3d mount = (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
                                    .toRotationMatrix();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = mount * base_from_optical;
  t.translation() = Eigen::Vector3d(x, y, z);
  return t;
}

World ParseWorld(const Json& json, const fs::path& file) {
  Fields root(json, file, "");
  const std::string format = root.RequiredString("format");
  if (format != kWorldFormat) {
    root.Fail("format", "expected \"" + std::string(kWorldFormat) + "\", got \"" + format + "\"");
  }
  const Json& version = root.Required("version");
  if (!version.is_number_integer() || version.get<int64_t>() != kWorldVersion) {
    root.Fail("version", "version " + version.dump() +
                             " of strata.world is not supported (this "
                             "build reads 1)");
  }
  World w;
  w.name = root.RequiredString("name");
  w.ceiling_height_m = root.Number("ceiling_height_m", w.ceiling_height_m, 0, 20);
  w.max_duration_s = root.Number("max_duration_s", w.max_duration_s, 1, 7200);
  root.Get("description");  // free text, ignored

  if (const Json* t = root.Get("textures")) {
    if (!t->is_object()) root.Fail("textures", "expected an object of named textures");
    for (auto it = t->begin(); it != t->end(); ++it) {
      w.textures[it.key()] = ParseTexture(Fields(*it, file, "/textures/" + it.key()));
    }
  }
  auto texture_ref = [&](Fields& f, const std::string& key, bool required) {
    std::string name = required ? f.RequiredString(key) : f.String(key, "");
    if (!name.empty() && !w.textures.count(name)) {
      f.Fail(key, "no texture named \"" + name + "\" in /textures");
    }
    return name;
  };
  w.floor_texture = texture_ref(root, "floor_texture", true);
  w.ceiling_texture = texture_ref(root, "ceiling_texture", w.ceiling_height_m > 0);

  // Parses every element of a top-level array with strict fields named by JSON pointer.
  auto each = [&](const std::string& key, bool required, const auto& parse) {
    const Json& array = root.Array(key, required);
    for (size_t i = 0; i < array.size(); ++i) {
      Fields f(array[i], file, "/" + key + "/" + std::to_string(i));
      parse(f);
      f.Done();
    }
  };
  each("walls", true, [&](Fields& f) {
    Wall wall;
    wall.points = f.Polyline("points", 2);
    wall.closed = f.Bool("closed", false);
    wall.thickness_m = f.Number("thickness_m", wall.thickness_m, 0.01, 2);
    wall.height_m =
        f.Number("height_m", w.ceiling_height_m > 0 ? w.ceiling_height_m : 2.5, 0.05, 20);
    wall.texture = texture_ref(f, "texture", true);
    for (size_t k = 1; k < wall.points.size(); ++k) {
      if ((wall.points[k] - wall.points[k - 1]).norm() < 1e-6) {
        f.Fail("points/" + std::to_string(k), "repeats the previous point");
      }
    }
    w.walls.push_back(std::move(wall));
  });

  each("doors", false, [&](Fields& f) {
    Door d;
    d.name = f.String("name", "");
    d.center = f.Point("center");
    d.width_m = f.Number("width_m", d.width_m, 0.3, 10);
    d.height_m = f.Number("height_m", d.height_m, 0.5, 20);
    w.doors.push_back(std::move(d));
  });

  each("rooms", false, [&](Fields& f) {
    Room r;
    r.name = f.RequiredString("name");
    r.polygon = f.Polyline("polygon", 3);
    w.rooms.push_back(std::move(r));
  });

  each("furniture", false, [&](Fields& f) {
    Furniture b;
    b.name = f.String("name", "");
    b.type = f.String("type", "box");
    if (b.type != "box" && b.type != "table") f.Fail("type", "expected \"box\" or \"table\"");
    b.center = f.Point("center");
    b.yaw_rad = f.Number("yaw_deg", 0, -360, 360) * kDeg;
    const auto s = f.Numbers("size_m", f.Required("size_m"), 3, 0.01, 50);
    b.size_m = {s[0], s[1], s[2]};
    b.top_thickness_m = f.Number("top_thickness_m", b.top_thickness_m, 0.005, 0.5);
    b.leg_width_m = f.Number("leg_width_m", b.leg_width_m, 0.01, 0.5);
    if (b.type == "table" && (b.top_thickness_m >= b.size_m.z() ||
                              2 * b.leg_width_m >= std::min(b.size_m.x(), b.size_m.y()))) {
      f.Fail("size_m", "a table must be taller than its top and wider than two legs");
    }
    b.texture = texture_ref(f, "texture", true);
    w.furniture.push_back(std::move(b));
  });

  std::set<std::string> object_names;
  each("objects", false, [&](Fields& f) {
    Object o;
    o.name = f.RequiredString("name");
    if (!object_names.insert(o.name).second) f.Fail("name", "repeats an earlier object's name");
    const Json& aliases = f.Array("aliases", false);
    for (size_t k = 0; k < aliases.size(); ++k) {
      if (!aliases[k].is_string()) f.Fail("aliases/" + std::to_string(k), "expected a string");
      o.aliases.push_back(aliases[k].get<std::string>());
    }
    o.center = f.Point("center");
    o.base_z_m = f.Number("base_z_m", 0, 0, 20);
    o.yaw_rad = f.Number("yaw_deg", 0, -360, 360) * kDeg;
    const auto s = f.Numbers("size_m", f.Required("size_m"), 3, 0.02, 10);
    o.size_m = {s[0], s[1], s[2]};
    o.style = f.String("style", o.style);
    static const std::set<std::string> kStyles = {"circles", "stripes", "grid", "waves", "stars"};
    if (!kStyles.count(o.style)) {
      f.Fail("style", "expected one of circles, stripes, grid, waves, stars");
    }
    o.color = f.Color("color", o.color);
    o.text = f.String("text", "");
    if (o.text.empty()) {
      for (char c : o.name)
        o.text += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    }
    w.objects.push_back(std::move(o));
  });

  ParseRoute(root.Required("route"), file, "/route", &w);

  if (const Json* m = root.Get("motion")) {
    Fields f(*m, file, "/motion");
    MotionLimits& l = w.motion;
    l.max_speed_mps = f.Number("max_speed_mps", l.max_speed_mps, 0.05, 1.0);
    l.max_yaw_rate_radps = f.Number("max_yaw_rate_radps", l.max_yaw_rate_radps, 0.05, 1.0);
    l.max_accel_mps2 = f.Number("max_accel_mps2", l.max_accel_mps2, 0.05, 2.0);
    l.max_yaw_accel_radps2 = f.Number("max_yaw_accel_radps2", l.max_yaw_accel_radps2, 0.05, 4.0);
    l.waypoint_radius_m = f.Number("waypoint_radius_m", l.waypoint_radius_m, 0.05, 3.0);
    l.turn_yaw_rate_radps =
        f.Number("turn_yaw_rate_radps", l.turn_yaw_rate_radps, 0.05, l.max_yaw_rate_radps);
    f.Done();
  }

  // Default Kinect mount: 0.3 m ahead of the axle, 1.1 m high, tilted 10 degrees down.
  w.camera.base_from_camera = CameraMount(0.3, 0.0, 1.1, 0.0, 10 * kDeg, 0.0);
  if (const Json* s = root.Get("sensors")) {
    Fields sensors(*s, file, "/sensors");
    if (const Json* l = sensors.Get("laser")) {
      Fields f(*l, file, "/sensors/laser");
      if (const Json* m = f.Get("mount")) {
        Fields mount(*m, file, "/sensors/laser/mount");
        w.laser.base_from_laser.x = mount.Number("x", w.laser.base_from_laser.x, -5, 5);
        w.laser.base_from_laser.y = mount.Number("y", w.laser.base_from_laser.y, -5, 5);
        w.laser.base_from_laser.yaw = mount.Number("yaw_deg", 0, -180, 180) * kDeg;
        w.laser.height_m = mount.Number("height_m", w.laser.height_m, 0.01, 5);
        mount.Done();
      }
      ParseLaser(std::move(f), w.laser);
    }
    if (const Json* c = sensors.Get("camera")) {
      Fields f(*c, file, "/sensors/camera");
      CameraSpec& k = w.camera;
      k.rate_hz = f.Number("rate_hz", k.rate_hz, 0.5, 30);
      k.width = f.Integer("width", k.width, 8, 4096);
      k.height = f.Integer("height", k.height, 8, 4096);
      k.fx = f.Number("fx", k.fx, 10, 1e4);
      k.fy = f.Number("fy", k.fy, 10, 1e4);
      k.cx = f.Number("cx", (k.width - 1) / 2.0, 0, k.width);
      k.cy = f.Number("cy", (k.height - 1) / 2.0, 0, k.height);
      k.depth_scale = f.Number("depth_scale", k.depth_scale, 100, 10000);
      if (const Json* m = f.Get("mount")) {
        Fields mount(*m, file, "/sensors/camera/mount");
        k.base_from_camera = CameraMount(mount.Number("x", 0.3, -5, 5), mount.Number("y", 0, -5, 5),
                                         mount.Number("z", 1.1, 0.05, 5),
                                         mount.Number("yaw_deg", 0, -180, 180) * kDeg,
                                         mount.Number("pitch_deg", 10, -89, 89) * kDeg,
                                         mount.Number("roll_deg", 0, -180, 180) * kDeg);
        mount.Done();
      }
      k.depth_min_m = f.Number("depth_min_m", k.depth_min_m, 0.05, 10);
      k.depth_max_m = f.Number("depth_max_m", k.depth_max_m, k.depth_min_m + 0.1, 20);
      k.depth_dropout_start_m =
          f.Number("depth_dropout_start_m", std::min(k.depth_dropout_start_m, k.depth_max_m),
                   k.depth_min_m, k.depth_max_m);
      if (k.depth_max_m * k.depth_scale > 65535) {
        f.Fail("depth_max_m", "depth_max_m * depth_scale must fit 16 bits (<= 65535)");
      }
      k.depth_sigma_coeff = f.Number("depth_sigma_coeff", k.depth_sigma_coeff, 0, 0.1);
      k.disparity_focal_px = f.Number("disparity_focal_px", k.disparity_focal_px, 10, 1e4);
      k.disparity_baseline_m = f.Number("disparity_baseline_m", k.disparity_baseline_m, 0.01, 1);
      k.disparity_subpixel = f.Number("disparity_subpixel", k.disparity_subpixel, 0, 1024);
      k.grazing_angle_rad =
          f.Number("grazing_angle_deg", k.grazing_angle_rad / kDeg, 10, 90) * kDeg;
      k.color_noise_sigma = f.Number("color_noise_sigma", k.color_noise_sigma, 0, 50);
      f.Done();
    }
    if (const Json* o = sensors.Get("odometry")) {
      Fields f(*o, file, "/sensors/odometry");
      OdometrySpec& d = w.odometry;
      d.rate_hz = f.Number("rate_hz", d.rate_hz, 1, 1000);
      d.translation_sigma_per_sqrt_m =
          f.Number("translation_sigma_per_sqrt_m", d.translation_sigma_per_sqrt_m, 0, 1);
      d.lateral_sigma_per_sqrt_m =
          f.Number("lateral_sigma_per_sqrt_m", d.lateral_sigma_per_sqrt_m, 0, 1);
      d.rotation_sigma_per_sqrt_rad =
          f.Number("rotation_sigma_per_sqrt_rad", d.rotation_sigma_per_sqrt_rad, 0, 1);
      d.rotation_sigma_per_sqrt_m =
          f.Number("rotation_sigma_per_sqrt_m", d.rotation_sigma_per_sqrt_m, 0, 1);
      d.translation_scale_bias =
          f.Number("translation_scale_bias", d.translation_scale_bias, -0.2, 0.2);
      d.yaw_bias_rad_per_m = f.Number("yaw_bias_rad_per_m", d.yaw_bias_rad_per_m, -0.2, 0.2);
      f.Done();
    }
    sensors.Done();
  }
  root.Done();
  return w;
}

World LoadWorld(const fs::path& path) { return ParseWorld(ReadJsonFile(path), path); }

namespace {

// The head every file made for one world shares: its format and version, the world it is for
// ("the route is for world ..."), and a free-text description.
void CheckWorldFileHead(Fields& root, const char* format_name, int version_read,
                        const std::string& what, const World& world) {
  const std::string format = root.RequiredString("format");
  if (format != format_name) {
    root.Fail("format", "expected \"" + std::string(format_name) + "\", got \"" + format + "\"");
  }
  const Json& version = root.Required("version");
  if (!version.is_number_integer() || version.get<int64_t>() != version_read) {
    root.Fail("version", "version " + version.dump() + " of " + format_name +
                             " is not supported (this build reads " + std::to_string(version_read) +
                             ")");
  }
  const std::string for_world = root.RequiredString("world");
  if (for_world != world.name) {
    root.Fail("world", what + " for world \"" + for_world + "\", not \"" + world.name + "\"");
  }
  root.Get("description");  // free text, ignored
}

}  // namespace

Json LoadRoute(const fs::path& path, World* world) {
  const Json json = ReadJsonFile(path);
  Fields root(json, path, "");
  CheckWorldFileHead(root, kRouteFormat, kRouteVersion, "the route is", *world);
  ParseRoute(root.Required("route"), path, "/route", world);
  root.Done();
  return json.at("route");
}

std::vector<Move> LoadMoves(const fs::path& path, World* world) {
  const Json json = ReadJsonFile(path);
  Fields root(json, path, "");
  CheckWorldFileHead(root, kMovesFormat, kMovesVersion, "the moves are", *world);
  const Json& list = root.Array("moves", true);
  if (list.empty()) root.Fail("moves", "expected at least one move");
  std::vector<Move> moves;
  std::set<std::pair<bool, size_t>> moved;
  for (size_t i = 0; i < list.size(); ++i) {
    Fields f(list[i], path, "/moves/" + std::to_string(i));
    const bool has_furniture = f.Get("furniture") != nullptr;
    const bool has_object = f.Get("object") != nullptr;
    if (has_furniture == has_object) {
      f.Fail("", "expected exactly one of \"furniture\" and \"object\" (the item's name)");
    }
    Move m;
    m.furniture = has_furniture;
    const std::string key = has_furniture ? "furniture" : "object";
    const std::string name = f.RequiredString(key);
    std::vector<size_t> matches;
    const size_t count = has_furniture ? world->furniture.size() : world->objects.size();
    for (size_t k = 0; k < count; ++k) {
      const std::string& n = has_furniture ? world->furniture[k].name : world->objects[k].name;
      if (n == name) matches.push_back(k);
    }
    if (matches.size() != 1) {
      f.Fail(key, matches.empty()
                      ? "no " + key + " named \"" + name + "\" in the world"
                      : std::to_string(matches.size()) + " pieces of furniture are named \"" +
                            name + "\"; a moved one needs a name of its own");
    }
    m.index = matches[0];
    if (!moved.insert({m.furniture, m.index}).second) {
      f.Fail(key, "\"" + name + "\" is moved twice");
    }
    m.center = f.Point("center");
    double& yaw =
        has_furniture ? world->furniture[m.index].yaw_rad : world->objects[m.index].yaw_rad;
    m.yaw_rad = f.Number("yaw_deg", yaw / kDeg, -360, 360) * kDeg;
    f.Done();
    (has_furniture ? world->furniture[m.index].center : world->objects[m.index].center) = m.center;
    yaw = m.yaw_rad;
    moves.push_back(m);
  }
  root.Done();
  return moves;
}

void ApplyMoves(const std::vector<Move>& moves, Json* world_json) {
  for (const Move& m : moves) {
    Json& item = (*world_json)[m.furniture ? "furniture" : "objects"][m.index];
    item["center"] = Json::array({m.center.x(), m.center.y()});
    item["yaw_deg"] = m.yaw_rad / kDeg;
  }
}

}  // namespace strata::sim

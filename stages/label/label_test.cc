// strata-label end to end on a simulated log (strata-sim renders a room with the paper's five
// objects; the database also holds real objects absent from it), plus the centroid, fusion and
// build-db units and the tool's handling of bad input.
#include "stages/label/label.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>

#include "common/error.h"
#include "common/file_io.h"
#include "common/manifest.h"
#include "formats/markers/markers.h"
#include "tests/support/testing.h"

namespace strata::label {
namespace {
namespace fs = std::filesystem;

// A 6 m x 6 m room, wallpapered like the ward example's Ward 1, with the ward's five objects
// (same names, sizes and printed faces; the fly and the fish on tables, as in the ward) around a
// point where the chair turns once in place.
constexpr const char* kRoomWorld = R"({"format": "strata.world", "version": 1, "name": "label-room",
 "ceiling_height_m": 2.5, "max_duration_s": 30, "floor_texture": "floor", "ceiling_texture": "ceiling",
 "textures": {
  "floor": {"pattern": "tiles", "color": [196, 188, 170], "accent": [110, 100, 90], "texels_per_m": 150, "repeat_m": 4.8},
  "ceiling": {"pattern": "plain", "color": [235, 235, 230], "accent": [200, 200, 200], "texels_per_m": 40, "repeat_m": 8},
  "wall": {"pattern": "wallpaper", "color": [170, 200, 225], "accent": [40, 70, 140], "texels_per_m": 150,
           "repeat_m": 10, "repeat_v_m": 2.5, "labels": ["WARD 1", "BED A"]}},
 "walls": [{"points": [[0, 0], [6, 0], [6, 6], [0, 6]], "closed": true, "thickness_m": 0.2, "texture": "wall"}],
 "furniture": [
  {"name": "Fly table", "type": "table", "center": [4.7, 4.1], "size_m": [0.6, 0.6, 0.75], "texture": "floor"},
  {"name": "Fish table", "type": "table", "center": [0.8, 4.2], "size_m": [0.6, 0.6, 0.75], "texture": "floor"}],
 "objects": [
  {"name": "Baxter", "aliases": ["the baxter robot", "baxter robot"], "center": [1.0, 1.2], "size_m": [0.7, 0.7, 1.3],
   "style": "grid", "color": [200, 40, 40], "text": "BAXTER", "yaw_deg": 30},
  {"name": "Robot dog", "aliases": ["dog", "the dog", "the robot dog"], "center": [5.0, 1.0], "size_m": [0.6, 0.6, 0.55],
   "style": "stars", "color": [230, 200, 60], "text": "DOG", "yaw_deg": -20},
  {"name": "Fly robot", "aliases": ["fly", "the fly", "drone"], "center": [4.7, 4.1], "base_z_m": 0.75, "size_m": [0.4, 0.4, 0.35],
   "style": "waves", "color": [60, 160, 220], "text": "FLY", "yaw_deg": 0},
  {"name": "Fox robot", "aliases": ["fox", "the fox"], "center": [3.0, 5.3], "size_m": [0.6, 0.6, 0.8],
   "style": "circles", "color": [240, 130, 30], "text": "FOX", "yaw_deg": 15},
  {"name": "Robot fish", "aliases": ["fish", "the fish"], "center": [0.8, 4.2], "base_z_m": 0.75, "size_m": [0.45, 0.45, 0.35],
   "style": "stripes", "color": [40, 180, 120], "text": "FISH", "yaw_deg": 0}],
 "route": {"start": {"x": 3.0, "y": 3.0, "yaw_deg": 0}, "waypoints": [{"x": 3.3, "y": 3.0, "turn_deg": 360}]}})";

void Link(const fs::path& target, const fs::path& link) {
  fs::create_directories(link.parent_path());
  fs::create_symlink(target, link);
}

// The true object centroids of a strata-sim log (truth/objects.json), by name.
std::map<std::string, Eigen::Vector3d> TrueCentroids(const fs::path& log) {
  std::map<std::string, Eigen::Vector3d> centroid;
  const Json truth = ReadJsonFile(log / "truth" / "objects.json");
  for (const Json& o : truth["objects"]) {
    centroid[o["name"].get<std::string>()] =
        Eigen::Vector3d(o["centroid_m"][0], o["centroid_m"][1], o["centroid_m"][2]);
  }
  return centroid;
}

TEST(LabelSim, EveryObjectIsOneMarkerWithin10cmAndAbsentObjectsNone) {
  const fs::path sim = strata::testing::ToolPath("sim");
  if (!fs::exists(sim)) GTEST_SKIP() << "strata-sim is not built";
  STRATA_DATA_OR_SKIP(books, "orb_objects/rtabmap_books");
  STRATA_DATA_OR_SKIP(desk, "orb_objects/tum_fr2_desk_objects");
  const fs::path dir = strata::testing::ScratchDir();
  WriteFileAtomic(dir / "room.json", kRoomWorld);
  const auto r = strata::testing::RunCommand(sim.string() + " " + (dir / "room.json").string() +
                                             " --threads 2 --out " + (dir / "log").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;

  // The database: the sim's five objects plus nine real objects that are not in the room.
  const fs::path db = dir / "db";
  fs::create_directories(db);
  for (const fs::directory_entry& e : fs::directory_iterator(dir / "log" / "objects")) {
    if (e.is_directory()) fs::copy(e.path(), db / e.path().filename());
  }
  for (int i = 4; i <= 8; ++i) {
    Link(books / (std::to_string(i) + ".png"), db / ("book_" + std::to_string(i)) / "cover.png");
  }
  for (const char* name : {"book", "teddy", "tissue_box", "phone"}) {
    Link(desk / (std::string(name) + ".png"), db / ("desk_" + std::string(name)) / "crop.png");
  }
  BuildDbOptions build;
  build.folder = db;
  build.out = dir / "db_built";
  ASSERT_EQ(RunBuildDb(build).objects.size(), 14u);

  Options options;
  options.log = dir / "log";
  options.trajectory = dir / "log" / "truth" / "trajectory.tum";
  options.db = dir / "db_built";
  options.grid = dir / "log" / "truth" / "grid.yaml";
  options.out = dir / "labels";
  options.threads = 2;
  options.progress = false;
  options.detector.scene.upsample = 2.0;
  const Summary s = label::Run(options);
  EXPECT_EQ(s.skipped, 0);

  std::map<std::string, Eigen::Vector3d> centroid = TrueCentroids(dir / "log");
  ASSERT_EQ(centroid.size(), 5u);
  const markers::MarkerSet set = markers::ReadMarkers(dir / "labels" / "markers.json");
  std::map<std::string, int> count;
  for (const markers::Marker& m : set.markers) {
    ++count[m.name];
    ASSERT_TRUE(centroid.count(m.name)) << "marker for " << m.name << ", which is not in the room";
    const double error = (m.position - centroid[m.name]).norm();
    std::printf("%-10s error %.3f m, spread %.3f m, %d observations, grid pixel (%d, %d)\n",
                m.name.c_str(), error, m.spread_m, m.observations,
                m.grid_pixel ? m.grid_pixel->x() : -1, m.grid_pixel ? m.grid_pixel->y() : -1);
    EXPECT_LT(error, 0.10) << m.name;
    EXPECT_TRUE(m.grid_pixel.has_value());
    EXPECT_GE(m.observations, 2);
  }
  for (const auto& [name, c] : centroid) EXPECT_EQ(count[name], 1) << name;
  EXPECT_TRUE(fs::exists(dir / "labels" / "manifest.json"));

  // The same inputs give the same bytes with one thread or two (every 4th frame, for time).
  options.every_n = 4;
  options.threads = 1;
  options.out = dir / "labels_t1";
  label::Run(options);
  options.threads = 2;
  options.out = dir / "labels_t2";
  label::Run(options);
  for (const char* file : {"markers.json", "detections.json", "manifest.json"}) {
    EXPECT_EQ(ReadFileBytes(dir / "labels_t1" / file), ReadFileBytes(dir / "labels_t2" / file))
        << file;
  }

  // Bad input fails with exit 1, names the file and leaves no manifest.
  const fs::path tool = strata::testing::ToolPath("label");
  const std::string base = tool.string() + " " + (dir / "log").string() + " ";
  const std::string traj = (dir / "log" / "truth" / "trajectory.tum").string();
  WriteFileAtomic(dir / "bad.tum", "# strata.trajectory 1\n0 1 2 3 0 0 0 1\n1 nan 2 3 0 0 0 1\n");
  const struct {
    std::string args, message;
  } bad[] = {
      {traj + " --db " + (dir / "db").string(), "no manifest.json"},
      {(dir / "bad.tum").string() + " --db " + (dir / "db_built").string(), "bad.tum:3"},
      {traj + " --db " + (dir / "missing").string(), "missing"},
  };
  for (size_t i = 0; i < std::size(bad); ++i) {
    const fs::path out = dir / ("bad_out_" + std::to_string(i));
    const auto b = strata::testing::RunCommand(base + bad[i].args + " --out " + out.string());
    EXPECT_EQ(b.exit_code, 1) << b.output;
    EXPECT_NE(b.output.find(bad[i].message), std::string::npos) << b.output;
    EXPECT_FALSE(fs::exists(out / "manifest.json"));
    EXPECT_FALSE(fs::exists(out / "markers.json"));
  }
}

// Issue 6 acceptance 2 on the bundled ward (examples/ward.json, seed 1), the label stage alone
// on the log's true trajectory. The log is cut after 30 s: the chair has turned once in place in
// Ward 1, where it sees Baxter, the robot dog and the fly robot; the fox and the fish (kitchen)
// are in the database but not in view, so they must make no marker. Every second keyframe, for
// time. (The full 130 s log, all frames: all five within 3 mm, see README.md; with the SLAM
// trajectory the figure belongs to tests/e2e.)
TEST(LabelWard, ObjectsSeenInWard1AreOneMarkerEachWithin10cmOthersNone) {
  const fs::path sim = strata::testing::ToolPath("sim");
  if (!fs::exists(sim)) GTEST_SKIP() << "strata-sim is not built";
  const fs::path dir = strata::testing::ScratchDir();
  const auto r = strata::testing::RunCommand(
      sim.string() + " " + (strata::testing::SourceDir() / "examples" / "ward.json").string() +
      " --seed 1 --max-duration 30 --threads 2 --out " + (dir / "log").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  BuildDbOptions build;
  build.folder = dir / "log" / "objects";
  build.out = dir / "db";
  ASSERT_EQ(RunBuildDb(build).objects.size(), 5u);

  Options options;
  options.log = dir / "log";
  options.trajectory = dir / "log" / "truth" / "trajectory.tum";
  options.db = dir / "db";
  options.out = dir / "labels";
  options.every_n = 2;
  options.threads = 2;
  options.progress = false;
  const Summary s = label::Run(options);
  EXPECT_EQ(s.skipped, 0);

  std::map<std::string, Eigen::Vector3d> centroid = TrueCentroids(dir / "log");
  ASSERT_EQ(centroid.size(), 5u);
  const std::set<std::string> in_view = {"Baxter", "Robot dog", "Fly robot"};
  std::map<std::string, int> count;
  for (const markers::Marker& m : markers::ReadMarkers(dir / "labels" / "markers.json").markers) {
    ++count[m.name];
    ASSERT_TRUE(in_view.count(m.name)) << "marker for " << m.name << ", not in view";
    const double error = (m.position - centroid[m.name]).norm();
    std::printf("ward %-10s error %.4f m, spread %.3f m, %d observations\n", m.name.c_str(), error,
                m.spread_m, m.observations);
    EXPECT_LT(error, 0.10) << m.name;  // the acceptance
    // Measured at most 3 mm; the face centre from the pixel mean (before the outline's centre
    // ray) put Baxter 4.2 cm too high on the full log.
    EXPECT_LT(error, 0.02) << m.name;
    EXPECT_GE(m.observations, 2);
  }
  for (const std::string& name : in_view) EXPECT_EQ(count[name], 1) << name;
  EXPECT_EQ(count.size(), in_view.size());

  // The first pass (every 4th frame) and its neighbours searched less than every frame, for the
  // same markers, byte for byte.
  options.search_every_n = 1;
  options.out = dir / "labels_every_frame";
  const Summary every = label::Run(options);
  EXPECT_LT(s.frames, every.frames);
  EXPECT_EQ(every.frames, 75);  // 150 frames, every 2nd
  EXPECT_EQ(ReadFileBytes(dir / "labels" / "markers.json"),
            ReadFileBytes(dir / "labels_every_frame" / "markers.json"));
}

TEST(LabelCentroid, PlaneInFrontOfTheCameraWithBackground) {
  // A fronto-parallel face at 2 m filling the outline, background at 4 m around it and a
  // few foreground pixels at 1 m: the centroid is the face's, pushed back 0.1 m.
  const Intrinsics k{500, 500, 320, 240, 1000, 0};
  cv::Mat depth(480, 640, CV_16UC1, cv::Scalar(4000));
  depth(cv::Rect(270, 190, 100, 100)).setTo(2000);
  depth(cv::Rect(300, 220, 4, 4)).setTo(1000);
  const std::array<cv::Point2f, 4> outline = {cv::Point2f(262, 182), cv::Point2f(378, 182),
                                              cv::Point2f(378, 298), cv::Point2f(262, 298)};
  const std::optional<Centroid> c = ObjectCentroid(depth, k, outline, 0.2, CentroidOptions{});
  ASSERT_TRUE(c.has_value());
  EXPECT_NEAR(c->face_camera.z(), 2.0, 1e-9);
  EXPECT_NEAR(c->face_camera.x(), 0.0, 1e-3);  // the shrunk outline is centred on u = 320
  EXPECT_NEAR(c->normal_camera.z(), -1.0, 1e-6);
  EXPECT_NEAR(c->object_camera.z(), 2.1, 1e-6);
  // No depth at all: no centroid, with the reason.
  std::string why;
  EXPECT_FALSE(ObjectCentroid(cv::Mat::zeros(480, 640, CV_16UC1), k, outline, 0, {}, &why));
  EXPECT_NE(why.find("depth pixels"), std::string::npos);
}

TEST(LabelCentroid, TiltedFaceCentreFromTheOutlineNotThePixelMean) {
  // A 0.8 m square face 2 m ahead, tilted 35 degrees (its lower half farther), background at
  // 4 m: the outline's centre ray meets the depth plane at the true centre, while the mean of
  // the depth pixels leans towards the near half (more pixels per square metre there).
  const Intrinsics k{500, 500, 320, 240, 1000, 0};
  const double tilt = 35.0 * M_PI / 180.0;
  const Eigen::Vector3d centre(0.1, 0.3, 2.0), u(1, 0, 0), v(0, std::cos(tilt), std::sin(tilt));
  const Eigen::Vector3d normal = u.cross(v);
  cv::Mat depth(480, 640, CV_16UC1, cv::Scalar(4000));
  for (int row = 0; row < depth.rows; ++row) {
    for (int col = 0; col < depth.cols; ++col) {
      const Eigen::Vector3d ray((col - k.cx) / k.fx, (row - k.cy) / k.fy, 1.0);
      const Eigen::Vector3d p = normal.dot(centre) / normal.dot(ray) * ray;
      if (std::abs((p - centre).dot(u)) <= 0.4 && std::abs((p - centre).dot(v)) <= 0.4) {
        depth.at<uint16_t>(row, col) = static_cast<uint16_t>(std::lround(p.z() * 1000));
      }
    }
  }
  std::array<cv::Point2f, 4> outline;
  const double su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d p = centre + 0.4 * su[i] * u + 0.4 * sv[i] * v;
    outline[i] = cv::Point2f(static_cast<float>(k.fx * p.x() / p.z() + k.cx),
                             static_cast<float>(k.fy * p.y() / p.z() + k.cy));
  }
  const std::optional<Centroid> c = ObjectCentroid(depth, k, outline, 0.16, CentroidOptions{});
  ASSERT_TRUE(c.has_value());
  const double face_error = (c->face_camera - centre).norm();
  const double mean_error = (c->surface_mean_camera - centre).norm();
  std::printf("tilted face: centre ray error %.4f m, pixel mean error %.4f m\n", face_error,
              mean_error);
  EXPECT_TRUE(c->centred_on_outline);
  EXPECT_LT(face_error, 0.003);
  EXPECT_GT(mean_error, 3 * face_error);
  EXPECT_LT(std::abs(c->normal_camera.dot(normal)), 1.0 + 1e-9);
  EXPECT_GT(std::abs(c->normal_camera.dot(normal)), 0.999);
  EXPECT_NEAR((c->object_camera - c->face_camera).norm(), 0.08, 1e-9);
  // With the option off, the face is the pixel mean (the earlier behaviour).
  CentroidOptions mean_only;
  mean_only.centre_on_outline = false;
  const std::optional<Centroid> m = ObjectCentroid(depth, k, outline, 0.16, mean_only);
  ASSERT_TRUE(m.has_value());
  EXPECT_FALSE(m->centred_on_outline);
  EXPECT_NEAR((m->face_camera - c->surface_mean_camera).norm(), 0.0, 1e-12);
}

TEST(LabelFusion, ClustersDropOutliersAndNeedTwoObservations) {
  std::vector<Observation> obs = {
      {0, 3, {1.00, 2.00, 0.5}, 40}, {0, 5, {1.04, 2.02, 0.5}, 30}, {0, 7, {0.98, 1.99, 0.52}, 20},
      {0, 9, {4.0, 4.0, 0.5}, 60},  // a false detection far away: dropped
      {1, 2, {7.0, 1.0, 0.3}, 25},  // a single observation: no marker
  };
  std::vector<Observation> reversed(obs.rbegin(), obs.rend());
  const std::vector<FusedObject> f = FuseObservations(obs, FusionOptions{});
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].object, 0);
  EXPECT_EQ(f[0].observations, 3);
  EXPECT_EQ(f[0].dropped, 1);
  EXPECT_EQ(f[0].keyframes, (std::vector<int64_t>{3, 5, 7}));
  EXPECT_NEAR(f[0].position.x(), 1.0067, 1e-3);
  EXPECT_GT(f[0].spread_m, 0.0);
  const std::vector<FusedObject> g = FuseObservations(reversed, FusionOptions{});
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0].position, f[0].position);  // the input order does not matter
}

TEST(LabelBuildDb, BadFoldersFailNamingTheFileAndWriteNothing) {
  STRATA_DATA_OR_SKIP(desk, "orb_objects/tum_fr2_desk_objects");
  const fs::path dir = strata::testing::ScratchDir();
  const fs::path tool = strata::testing::ToolPath("label");
  auto build = [&](const fs::path& folder, const fs::path& out) {
    return strata::testing::RunCommand(tool.string() + " build-db " + folder.string() + " --out " +
                                       out.string());
  };
  Link(desk / "book.png", dir / "db" / "book" / "book.png");
  WriteFileAtomic(dir / "db" / "book" / "object.json",
                  R"({"format": "strata.object", "version": 1, "aliases": ["the book"],
                      "size_m": {"width": 0.2, "height": 0.13}})");
  auto ok = build(dir / "db", dir / "ok");
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  const objectdb::Database db = LoadDatabase(dir / "ok");
  ASSERT_EQ(db.objects.size(), 1u);
  EXPECT_EQ(db.objects[0].aliases, std::vector<std::string>{"the book"});
  EXPECT_DOUBLE_EQ(db.objects[0].width_m, 0.2);
  // Same input, same bytes.
  ASSERT_EQ(build(dir / "db", dir / "ok2").exit_code, 0);
  EXPECT_EQ(ReadFileBytes(dir / "ok" / "objects.odb"), ReadFileBytes(dir / "ok2" / "objects.odb"));
  EXPECT_EQ(ReadFileBytes(dir / "ok" / "manifest.json"),
            ReadFileBytes(dir / "ok2" / "manifest.json"));

  struct Case {
    const char* what;
    std::function<void(const fs::path&)> make;
    const char* message;
  };
  const std::vector<Case> cases = {
      {"version",
       [&](const fs::path& d) {
         Link(desk / "book.png", d / "book" / "a.png");
         WriteFileAtomic(d / "book" / "object.json",
                         R"({"format": "strata.object", "version": 3})");
       },
       "version 3 is not supported"},
      {"field",
       [&](const fs::path& d) {
         Link(desk / "book.png", d / "book" / "a.png");
         WriteFileAtomic(d / "book" / "object.json",
                         R"({"format": "strata.object", "version": 1, "colour": 1})");
       },
       "unknown field /colour"},
      {"size",
       [&](const fs::path& d) {
         Link(desk / "book.png", d / "book" / "a.png");
         WriteFileAtomic(d / "book" / "object.json",
                         R"({"format": "strata.object", "version": 1, "size_m": {"width": -1}})");
       },
       "/size_m/width"},
      {"json",
       [&](const fs::path& d) {
         Link(desk / "book.png", d / "book" / "a.png");
         WriteFileAtomic(d / "book" / "object.json", R"({"format": )");
       },
       "object.json"},
      {"empty", [&](const fs::path& d) { fs::create_directories(d / "book"); },
       "no reference image"},
      {"stray",
       [&](const fs::path& d) {
         Link(desk / "book.png", d / "book" / "a.png");
         WriteFileAtomic(d / "book" / "notes.txt", "x");
       },
       "unexpected file"},
      {"image",
       [&](const fs::path& d) {
         fs::create_directories(d / "book");
         WriteFileAtomic(d / "book" / "a.png", "not a png");
       },
       "cannot decode"},
      {"none", [&](const fs::path& d) { fs::create_directories(d); }, "no object folders"},
  };
  for (const Case& c : cases) {
    const fs::path in = dir / (std::string("in_") + c.what),
                   out = dir / (std::string("out_") + c.what);
    fs::create_directories(in);
    c.make(in);
    const auto r = build(in, out);
    EXPECT_EQ(r.exit_code, 1) << c.what << ": " << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.what << ": " << r.output;
    EXPECT_FALSE(fs::exists(out / "objects.odb")) << c.what;
    EXPECT_FALSE(fs::exists(out / "manifest.json")) << c.what;
  }
  // The detector refuses a database folder that was never built.
  EXPECT_THROW(LoadDatabase(dir / "db"), Error);
}

}  // namespace
}  // namespace strata::label

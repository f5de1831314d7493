// PCD through PCL: the only translation unit of this library that includes PCL.
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include "common/error.h"
#include "common/file_io.h"
#include "formats/cloud/cloud.h"

namespace strata::cloud {
namespace fs = std::filesystem;

namespace {

struct Header {
  std::vector<std::string> fields;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  uint64_t width = 0, height = 0, points = 0;
  int width_line = 0, height_line = 0, points_line = 0;  // 0: the line is absent
  std::string data;
  size_t data_offset = 0;
};

// Our own look at the header first: PCL's reader trusts the declared sizes.
Header ReadHeader(const fs::path& path, uint64_t file_size) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ErrorInFile(path, "cannot open");
  Header h;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.size() > 4096) throw ErrorAtLine(path, line_no, "PCD header line too long");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    std::string key;
    s >> key;
    auto read_u64 = [&](uint64_t* v) {
      long double d;
      if (!(s >> d) || d < 0 || d != std::floor(d) || d > 1e12) {
        throw ErrorAtLine(path, line_no, key + " must be a non-negative integer");
      }
      *v = static_cast<uint64_t>(d);
    };
    if (key == "FIELDS") {
      std::string f;
      while (s >> f) h.fields.push_back(f);
    } else if (key == "SIZE") {
      int v;
      while (s >> v) h.sizes.push_back(v);
    } else if (key == "TYPE") {
      char c;
      while (s >> c) h.types.push_back(c);
    } else if (key == "COUNT") {
      int v;
      while (s >> v) h.counts.push_back(v);
    } else if (key == "WIDTH") {
      read_u64(&h.width);
      h.width_line = line_no;
    } else if (key == "HEIGHT") {
      read_u64(&h.height);
      h.height_line = line_no;
    } else if (key == "POINTS") {
      read_u64(&h.points);
      h.points_line = line_no;
    } else if (key == "DATA") {
      s >> h.data;
      h.data_offset = static_cast<size_t>(in.tellg());
      break;
    }
  }
  if (h.data.empty()) throw ErrorInFile(path, "PCD header has no DATA line");
  if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed") {
    throw ErrorAtLine(path, line_no, "unknown PCD DATA encoding '" + h.data + "'");
  }
  if (h.fields.empty() || h.sizes.size() != h.fields.size() || h.types.size() != h.fields.size()) {
    throw ErrorInFile(path, "PCD header: FIELDS, SIZE and TYPE must list the same number of items");
  }
  if (h.counts.empty()) h.counts.assign(h.fields.size(), 1);
  // Absurd sizes are refused at the header line that declares them, before anything is
  // allocated; WIDTH and HEIGHT each within the limit keep their product from overflowing.
  auto refuse_absurd = [&](uint64_t n, int line, const char* what) {
    if (n <= kMaxPoints) return;
    const std::string message = std::string("PCD declares ") + std::to_string(n) + " " + what +
                                ", more than " + std::to_string(kMaxPoints);
    if (line > 0) throw ErrorAtLine(path, line, message);
    throw ErrorInFile(path, message);
  };
  refuse_absurd(h.points, h.points_line, "points");
  refuse_absurd(h.width, h.width_line, "points (WIDTH)");
  refuse_absurd(h.height, h.height_line, "points (HEIGHT)");
  if (h.height == 0) h.height = 1;
  if (h.points == 0) h.points = h.width * h.height;
  refuse_absurd(h.points, h.width_line, "points (WIDTH x HEIGHT)");
  if (h.width * h.height != h.points) {
    const std::string message = "PCD header: WIDTH x HEIGHT (" + std::to_string(h.width) + " x " +
                                std::to_string(h.height) + ") differs from POINTS " +
                                std::to_string(h.points);
    if (h.points_line > 0) throw ErrorAtLine(path, h.points_line, message);
    throw ErrorInFile(path, message);
  }
  uint64_t point_bytes = 0;
  for (size_t i = 0; i < h.fields.size(); ++i) {
    if (h.sizes[i] < 1 || h.sizes[i] > 8 || h.counts[i] < 1 || h.counts[i] > 1 << 16) {
      throw ErrorInFile(path, "PCD header: field '" + h.fields[i] + "' has an invalid SIZE/COUNT");
    }
    point_bytes += static_cast<uint64_t>(h.sizes[i]) * h.counts[i];
  }
  const uint64_t available = file_size - std::min<uint64_t>(file_size, h.data_offset);
  if (h.data == "binary" && point_bytes * h.points > available) {
    throw ErrorAtOffset(path, h.data_offset,
                        "binary PCD data holds " + std::to_string(available) + " bytes, " +
                            std::to_string(h.points) + " points need " +
                            std::to_string(point_bytes * h.points));
  }
  if (h.data == "binary_compressed") {
    if (available < 8) throw ErrorAtOffset(path, h.data_offset, "compressed PCD data truncated");
    in.seekg(static_cast<std::streamoff>(h.data_offset));
    uint32_t sizes[2];
    in.read(reinterpret_cast<char*>(sizes), 8);
    if (sizes[0] + uint64_t{8} > available) {
      throw ErrorAtOffset(path, h.data_offset,
                          "compressed PCD data declares " + std::to_string(sizes[0]) +
                              " bytes, the file holds " + std::to_string(available - 8));
    }
    if (sizes[1] != point_bytes * h.points) {
      throw ErrorAtOffset(path, h.data_offset + 4,
                          "compressed PCD data decompresses to " + std::to_string(sizes[1]) +
                              " bytes, " + std::to_string(h.points) + " points need " +
                              std::to_string(point_bytes * h.points));
    }
  }
  return h;
}

bool Has(const Header& h, const std::string& name) {
  for (const auto& f : h.fields) {
    if (f == name) return true;
  }
  return false;
}

}  // namespace

void WritePcd(const fs::path& path, const Cloud& cloud, const std::string& comment) {
  pcl::PointCloud<pcl::PointXYZRGBL> pc;
  pc.resize(cloud.points.size());
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    const Point& p = cloud.points[i];
    auto& q = pc.points[i];
    q.x = p.x;
    q.y = p.y;
    q.z = p.z;
    q.r = p.r;
    q.g = p.g;
    q.b = p.b;
    q.a = 255;
    q.label = p.label;
  }
  const bool organised =
      cloud.height > 1 && static_cast<uint64_t>(cloud.width) * cloud.height == cloud.points.size();
  pc.width = organised ? cloud.width : static_cast<uint32_t>(cloud.points.size());
  pc.height = organised ? cloud.height : 1;
  pc.is_dense = false;
  for (const auto& q : pc.points) pc.is_dense = pc.is_dense || std::isfinite(q.x);
  pc.is_dense = true;
  for (const auto& q : pc.points) {
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) pc.is_dense = false;
  }
  // PCL writes its own header; ours goes in as comment lines after the first line.
  WriteFileAtomicVia(path, [&](const fs::path& temp) {
    pcl::PCDWriter writer;
    if (writer.writeBinaryCompressed(temp.string(), pc) != 0) {
      throw ErrorInFile(path, "PCL could not write the PCD file");
    }
    std::string bytes = ReadFileText(temp);
    const size_t first = bytes.find('\n');
    std::string extra = std::string("# ") + kPcdFormat + " " + std::to_string(kPcdVersion) + "\n";
    std::istringstream lines(comment);
    std::string line;
    while (std::getline(lines, line)) extra += "# " + line + "\n";
    bytes.insert(first + 1, extra);
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw ErrorInFile(path, "cannot write");
  });
}

Cloud ReadPcd(const fs::path& path) {
  std::error_code ec;
  const uint64_t size = fs::file_size(path, ec);
  if (ec) throw ErrorInFile(path, "cannot read: " + ec.message());
  const Header h = ReadHeader(path, size);
  if (!Has(h, "x") || !Has(h, "y") || !Has(h, "z")) {
    throw ErrorInFile(path, "PCD has no x y z fields");
  }
  pcl::PCLPointCloud2 blob;
  pcl::PCDReader reader;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0;
  if (reader.read(path.string(), blob, origin, orientation, version) < 0) {
    throw ErrorInFile(path, "PCL could not read the PCD data");
  }
  Cloud cloud;
  cloud.width = blob.width;
  cloud.height = blob.height;
  cloud.has_rgb = Has(h, "rgb") || Has(h, "rgba");
  cloud.has_label = Has(h, "label");
  pcl::PointCloud<pcl::PointXYZ> xyz;
  pcl::fromPCLPointCloud2(blob, xyz);
  cloud.points.resize(xyz.size());
  for (size_t i = 0; i < xyz.size(); ++i) {
    cloud.points[i].x = xyz.points[i].x;
    cloud.points[i].y = xyz.points[i].y;
    cloud.points[i].z = xyz.points[i].z;
  }
  if (cloud.has_rgb) {
    pcl::PointCloud<pcl::PointXYZRGBA> rgb;
    pcl::fromPCLPointCloud2(blob, rgb);
    for (size_t i = 0; i < rgb.size(); ++i) {
      cloud.points[i].r = rgb.points[i].r;
      cloud.points[i].g = rgb.points[i].g;
      cloud.points[i].b = rgb.points[i].b;
    }
  }
  if (cloud.has_label) {
    pcl::PointCloud<pcl::PointXYZL> labels;
    pcl::fromPCLPointCloud2(blob, labels);
    for (size_t i = 0; i < labels.size(); ++i) cloud.points[i].label = labels.points[i].label;
  }
  return cloud;
}

}  // namespace strata::cloud

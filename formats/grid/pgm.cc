// PGM (netpbm P5, maxval 255): the image of map_server's file pair.
#include <string>

#include "common/error.h"
#include "common/file_io.h"
#include "formats/grid/grid.h"

namespace strata::grid {
namespace fs = std::filesystem;

std::string EncodePgm(const PgmImage& image) {
  std::string out = "P5\n";
  for (const std::string& c : image.comments) out += "# " + c + "\n";
  out += std::to_string(image.width) + " " + std::to_string(image.height) + "\n255\n";
  out.append(reinterpret_cast<const char*>(image.pixels.data()), image.pixels.size());
  return out;
}

namespace {

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

// Header tokens of a netpbm file with '#' comments between them.
class PgmHeaderParser {
 public:
  PgmHeaderParser(std::string_view bytes, const fs::path& name) : b_(bytes), name_(name) {}
  // Skips whitespace and comments, collecting comment text.
  void SkipSpace(std::vector<std::string>* comments) {
    while (pos_ < b_.size()) {
      if (IsSpace(b_[pos_])) {
        ++pos_;
      } else if (b_[pos_] == '#') {
        size_t end = b_.find('\n', pos_);
        if (end == std::string_view::npos) end = b_.size();
        std::string text(b_.substr(pos_ + 1, end - pos_ - 1));
        while (!text.empty() && (text.back() == '\r')) text.pop_back();
        if (!text.empty() && text.front() == ' ') text.erase(0, 1);
        comments->push_back(text);
        pos_ = end;
      } else {
        break;
      }
    }
  }
  int64_t Number(const char* what, std::vector<std::string>* comments) {
    SkipSpace(comments);
    const size_t start = pos_;
    int64_t value = 0;
    while (pos_ < b_.size() && b_[pos_] >= '0' && b_[pos_] <= '9') {
      value = value * 10 + (b_[pos_] - '0');
      if (value > (int64_t{1} << 40))
        throw ErrorAtOffset(name_, start, std::string(what) + " is absurdly large");
      ++pos_;
    }
    if (pos_ == start)
      throw ErrorAtOffset(name_, start, std::string("expected ") + what + " (a decimal number)");
    return value;
  }
  size_t pos_ = 0;
  std::string_view b_;
  const fs::path& name_;
};

}  // namespace

PgmImage DecodePgm(std::string_view bytes, const fs::path& name) {
  if (bytes.size() < 2 || bytes[0] != 'P' || bytes[1] != '5') {
    throw ErrorAtOffset(name, 0, "expected the PGM magic 'P5' (binary greymap)");
  }
  PgmImage image;
  PgmHeaderParser p(bytes, name);
  p.pos_ = 2;
  const int64_t width = p.Number("width", &image.comments);
  const int64_t height = p.Number("height", &image.comments);
  const size_t maxval_offset = p.pos_;
  const int64_t maxval = p.Number("maxval", &image.comments);
  if (maxval != 255)
    throw ErrorAtOffset(name, maxval_offset,
                        "expected maxval 255, found " + std::to_string(maxval));
  if (p.pos_ >= bytes.size() || !IsSpace(bytes[p.pos_])) {
    throw ErrorAtOffset(name, p.pos_, "expected one whitespace byte before the pixels");
  }
  ++p.pos_;
  if (width <= 0 || height <= 0 || width > kMaxSide || height > kMaxSide ||
      width * height > kMaxCells) {
    throw ErrorAtOffset(name, 3,
                        "image size " + std::to_string(width) + " x " + std::to_string(height) +
                            " is outside 1.." + std::to_string(kMaxSide) + " per side");
  }
  const uint64_t need = static_cast<uint64_t>(width * height);
  const uint64_t have = bytes.size() - p.pos_;
  if (have < need) {
    throw ErrorAtOffset(name, bytes.size(),
                        "truncated pixels: expected " + std::to_string(need) +
                            " bytes after offset " + std::to_string(p.pos_) + ", found " +
                            std::to_string(have));
  }
  if (have > need) throw ErrorAtOffset(name, p.pos_ + need, "unexpected bytes after the pixels");
  image.width = static_cast<int>(width);
  image.height = static_cast<int>(height);
  image.pixels.assign(bytes.begin() + p.pos_, bytes.end());
  return image;
}

PgmImage ReadPgm(const fs::path& path) {
  const std::string bytes = ReadFileText(path, uint64_t{kMaxCells} + 4096);
  return DecodePgm(bytes, path);
}

}  // namespace strata::grid

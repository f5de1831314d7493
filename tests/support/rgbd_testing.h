#pragma once
// Test helper for the RGB-D stages: strata logs built from the TUM-style folders of
// ../shared/data (intrinsics.txt "w h fx fy cx cy depth_scale", associations.txt
// "t rgb t depth"), with the images linked in place (symbolic links, nothing copied).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace strata::rgbd_testing {

// Builds a log in `log_dir` from the first `max_frames` frames (all when < 0) of `data`.
// `groundtruth` names a TUM trajectory file inside `data` (map_from_camera) or is empty.
void MakeTumStyleLog(const std::filesystem::path& data, const std::filesystem::path& log_dir,
                     const std::string& groundtruth, int max_frames = -1);

struct ImageFrame {
  std::filesystem::path color;                 // colour image file
  std::optional<std::filesystem::path> depth;  // 16-bit depth; absent = no depth (all zero)
};
// Builds a log from single images (stamps 1, 2, 3, … s), re-encoding them into the log.
// Intrinsics are read from `intrinsics_file`.
void MakeImageLog(const std::vector<ImageFrame>& frames,
                  const std::filesystem::path& intrinsics_file,
                  const std::filesystem::path& log_dir);

}  // namespace strata::rgbd_testing

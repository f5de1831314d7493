#pragma once
// File access with the project's guarantees: reads are bounded before anything is allocated,
// writes are atomic (temporary file in the same folder, fsync, rename), so a file that exists
// under its final name is always complete.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace strata {

// Files larger than this are refused by ReadFileBytes unless a caller passes a larger limit.
inline constexpr uint64_t kDefaultMaxFileBytes = uint64_t{4} << 30;

// Reads a whole file. Throws Error naming the file if it is missing, unreadable, or larger
// than max_bytes.
std::vector<uint8_t> ReadFileBytes(const std::filesystem::path& path,
                                   uint64_t max_bytes = kDefaultMaxFileBytes);
std::string ReadFileText(const std::filesystem::path& path,
                         uint64_t max_bytes = kDefaultMaxFileBytes);

// Writes `path` atomically: `write` fills a stream bound to a temporary file beside `path`;
// on success the file is flushed, fsync'd and renamed over `path`. On any failure (exception
// from `write`, full disk, unwritable folder) the temporary file is removed, `path` is left as
// it was, and Error is thrown naming `path`.
void WriteFileAtomic(const std::filesystem::path& path,
                     const std::function<void(std::ostream&)>& write);
void WriteFileAtomic(const std::filesystem::path& path, std::string_view bytes);

// For libraries that only write to a file name (PCL, OpenCV, OctoMap, OpenEXR): `write` gets a
// temporary path in the same folder with the same extension; it is renamed over `path` when
// `write` returns. Same failure guarantees as above.
void WriteFileAtomicVia(const std::filesystem::path& path,
                        const std::function<void(const std::filesystem::path& temp)>& write);

// Removes the temporary files that atomic writes of a killed process left under `dir` (and its
// sub-folders): only names of the exact form WriteFileAtomic* uses, NAME.tmp.PID.N.EXT (EXT the
// extension of NAME, possibly empty), and only when process PID is no longer running, so a live
// writer's temporary is never touched. Returns the paths removed. cli::Tool calls it on a
// stage's --out folder before the stage runs. Missing `dir`: nothing to do.
std::vector<std::filesystem::path> RemoveStaleTemporaries(const std::filesystem::path& dir);
// True when `name` (a file name) has the form of an atomic write's temporary; *pid receives PID.
bool IsAtomicTemporaryName(const std::string& name, long long* pid);

// Creates `dir` (and parents) or throws Error if it cannot be created or is not writable.
void EnsureWritableDirectory(const std::filesystem::path& dir);

// Lower-case hex SHA-256 of bytes or of a file's contents.
std::string Sha256Hex(std::string_view bytes);
std::string Sha256OfFile(const std::filesystem::path& path);

// Resolves `relative` (as written inside a manifest in folder `base`) and refuses absolute paths
// and any path that leaves `base` ('..' escapes). Throws Error naming `manifest`.
std::filesystem::path ResolveInside(const std::filesystem::path& base, const std::string& relative,
                                    const std::filesystem::path& manifest);

}  // namespace strata

// Cheap identities of files and folders, to tell whether a plan, a segment or a batch
// output was made from the same input and rig: not cryptographic, only "the same bytes".
#pragma once

#include <cstdint>
#include <string>

namespace retarget {

// FNV-1a, 64 bits, as 16 hex digits; `seed` chains calls.
std::string HashText(const std::string& text);
uint64_t HashBytes(const char* data, size_t size, uint64_t seed = 1469598103934665603ULL);

// A file's size with a hash of its first and last MiB and one in its middle (an hour of
// video is not read through for it). RunError when it cannot be read.
std::string FileFingerprint(const std::string& path);

// Every regular file under `folder` (names relative to it, sizes and whole contents), in
// name order: a rig's photos, points and rig.yaml.
std::string FolderFingerprint(const std::string& folder);

}  // namespace retarget

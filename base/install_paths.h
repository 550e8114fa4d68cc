// Where the running executable finds the data it ships with (models, the compiled landmark
// model): beside its installed place, <prefix>/share/retarget/, when it is installed
// (`cmake --install`, the Debian package), else where the build left them.
#pragma once

#include <string>

namespace retarget {

// <folder of the executable>/../share/retarget/<relative> when that file exists, else `built`.
std::string DataFile(const std::string& relative, const std::string& built);

// The folder the running executable is in ("" when it cannot be told).
std::string ExecutableFolder();

}  // namespace retarget

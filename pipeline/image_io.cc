#include "pipeline/image_io.h"

#include <dlfcn.h>

#include <vector>

#include "pipeline/error.h"

namespace retarget {

namespace {

struct Codecs {
  using Read = cv::Mat (*)(const std::string&, int);
  using Write = bool (*)(const std::string&, cv::InputArray, const std::vector<int>&);
  Read read = nullptr;
  Write write = nullptr;
};

// The library CMake found at build time (its soname), and its two functions by their
// (Itanium C++ ABI) names.
const Codecs& Load() {
  static const Codecs codecs = [] {
    void* library = ::dlopen(RETARGET_IMGCODECS_LIBRARY, RTLD_NOW | RTLD_LOCAL);
    if (!library) throw RunError(std::string("cannot load OpenCV's image codecs: ") + ::dlerror());
    Codecs c;
    c.read = reinterpret_cast<Codecs::Read>(
        ::dlsym(library, "_ZN2cv6imreadERKNSt7__cxx1112basic_stringIcSt11char_traitsIcESaIcEEEi"));
    c.write = reinterpret_cast<Codecs::Write>(
        ::dlsym(library,
                "_ZN2cv7imwriteERKNSt7__cxx1112basic_stringIcSt11char_traitsIcESaIcEEERKNS_"
                "11_InputArrayERKSt6vectorIiSaIiEE"));
    if (!c.read || !c.write)
      throw RunError(std::string(RETARGET_IMGCODECS_LIBRARY) +
                     " does not have cv::imread and cv::imwrite");
    return c;
  }();
  return codecs;
}

}  // namespace

cv::Mat ReadImageFile(const std::string& path, int flags) { return Load().read(path, flags); }

bool WriteImageFile(const std::string& path, const cv::Mat& image) {
  return Load().write(path, image, {});
}

}  // namespace retarget

#include "media/image_io.h"

#include <dlfcn.h>

#include <vector>

#include "base/error.h"
#include "base/safe_output.h"

namespace retarget {

namespace {

using Write = bool (*)(const std::string&, cv::InputArray, const std::vector<int>&);

// cv::imwrite in the library CMake found at build time (its soname), by its (Itanium C++
// ABI) name.
Write Load() {
  static const Write write = [] {
    void* library = ::dlopen(RETARGET_IMGCODECS_LIBRARY, RTLD_NOW | RTLD_LOCAL);
    if (!library) throw RunError(std::string("cannot load OpenCV's image codecs: ") + ::dlerror());
    const auto w = reinterpret_cast<Write>(
        ::dlsym(library,
                "_ZN2cv7imwriteERKNSt7__cxx1112basic_stringIcSt11char_traitsIcESaIcEEERKNS_"
                "11_InputArrayERKSt6vectorIiSaIiEE"));
    if (!w) throw RunError(std::string(RETARGET_IMGCODECS_LIBRARY) + " does not have cv::imwrite");
    return w;
  }();
  return write;
}

}  // namespace

bool WriteImageFile(const std::string& path, const cv::Mat& image) {
  return Load()(path, image, {});
}

void WriteImageSafely(const std::string& path, const cv::Mat& image, bool overwrite) {
  SafeOutput out(path, overwrite);
  bool ok = false;
  try {
    ok = WriteImageFile(out.temp_path(), image);
  } catch (const cv::Exception& e) {
    throw RunError(path + ": cannot write the image: " + e.what());
  }
  if (!ok) throw RunError(path + ": cannot write an image of this type (use .png or .jpg)");
  out.Commit();
}

}  // namespace retarget

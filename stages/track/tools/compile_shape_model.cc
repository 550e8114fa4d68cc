// Build step: writes dlib's 68-point landmark model compiled (ShapeModel::WriteCompiled), so
// that a run maps it ready-made instead of parsing 100 MB (stages/track/shape_model.h). Made
// from the installed libdlib-data at build time; a run whose model file differs from the one
// compiled (another file, or the package updated since) reads that file as before.
#include <exception>
#include <iostream>

#include "stages/track/shape_model.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: compile_shape_model MODEL.dat OUTPUT\n";
    return 2;
  }
  try {
    retarget::ShapeModel::Read(argv[1]).WriteCompiled(argv[2], argv[1]);
  } catch (const std::exception& e) {
    std::cerr << argv[1] << ": " << e.what() << "\n";
    return 1;
  }
  return 0;
}

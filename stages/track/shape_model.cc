#include "stages/track/shape_model.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "base/safe_output.h"

namespace retarget {

namespace {

// dlib's serialization, as dlib/serialize.h writes it: an integer is a control byte (bit 7:
// negative, low nibble: how many little-endian bytes follow, 1 to 8) and its magnitude; a
// float is an int64 mantissa and an int16 exponent, each written so; a std::vector is its
// size (unsigned long) and its elements; a column matrix is -rows, -columns (negative since
// dlib 18) and its elements.
class DlibReader {
 public:
  explicit DlibReader(const std::string& path) : fd_(::open(path.c_str(), O_RDONLY | O_CLOEXEC)) {
    if (fd_ < 0) throw std::runtime_error(std::strerror(errno));
    struct stat st {};
    if (::fstat(fd_, &st) == 0) size_ = static_cast<size_t>(st.st_size);
#ifdef POSIX_FADV_SEQUENTIAL
    ::posix_fadvise(fd_, 0, 0, POSIX_FADV_SEQUENTIAL);
#endif
    buffer_.resize(kBlock + kMaxItem);
  }
  ~DlibReader() { ::close(fd_); }
  DlibReader(const DlibReader&) = delete;
  DlibReader& operator=(const DlibReader&) = delete;

  size_t FileSize() const { return size_; }

  unsigned long Unsigned() {
    Need(9);
    const unsigned char control = buffer_[pos_++] & 0x8F;
    if (control == 0 || control > 8) throw std::runtime_error("bad integer at byte " + Where());
    return Magnitude(control);
  }
  [[gnu::always_inline]] long long Signed(unsigned max_bytes) {
    Need(9);
    const unsigned char control = buffer_[pos_++];
    const unsigned size = control & 0x0F;
    if (size == 0 || size > max_bytes) throw std::runtime_error("bad integer at byte " + Where());
    const auto magnitude = static_cast<long long>(Magnitude(size));
    return control & 0x80 ? -magnitude : magnitude;
  }
  float Float() {
    Need(12);
    // The older format wrote floats as text, whose bytes all have some of bits 0x70 set.
    if (buffer_[pos_] & 0x70)
      throw std::runtime_error("a float in dlib's old text format at byte " + Where());
    const long long mantissa = Signed(8);
    const long long exponent = Signed(2);
    if (exponent >= 32000 || exponent < -32768)  // dlib's codes for inf, -inf and NaN
      throw std::runtime_error("a value that is not finite at byte " + Where());
    // As dlib's float_details converts it back: ldexp(float(mantissa), exponent). A float's
    // mantissa has 24 bits, which double holds exactly, so one rounding of the exact product
    // gives the same float without the library call.
    if (mantissa > -(1 << 24) && mantissa < (1 << 24) && exponent > -1000 && exponent < 1000)
      return static_cast<float>(static_cast<double>(mantissa) * Pow2(static_cast<int>(exponent)));
    return std::ldexp(static_cast<float>(mantissa), static_cast<int>(exponent));
  }
  // A count that the rest of the file must be able to hold (each element takes at least
  // `min_bytes`), so that a corrupt count cannot ask for unbounded memory.
  size_t Count(size_t min_bytes, const char* what) {
    const unsigned long n = Unsigned();
    if (n > size_ / min_bytes) throw std::runtime_error(std::string("implausible ") + what);
    return n;
  }

 private:
  static constexpr size_t kBlock = size_t{1} << 20;
  static constexpr size_t kMaxItem = 16;

  static double Pow2(int e) {
    uint64_t bits = uint64_t(e + 1023) << 52;
    double d;
    std::memcpy(&d, &bits, sizeof d);
    return d;
  }
  // `size` (1 to 8) little-endian bytes; the buffer has room to read 8 whatever `size` is.
  [[gnu::always_inline]] unsigned long long Magnitude(unsigned size) {
    if (end_ - pos_ < size) Truncated();
    uint64_t value;
    std::memcpy(&value, buffer_.data() + pos_, sizeof value);
    static_assert(std::endian::native == std::endian::little);
    if (size < 8) value &= (uint64_t{1} << (8 * size)) - 1;
    pos_ += size;
    return value;
  }
  std::string Where() const { return std::to_string(consumed_ + pos_); }

  // At least `n` (<= kMaxItem) bytes are in the buffer, or the file is truncated.
  [[gnu::always_inline]] void Need(size_t n) {
    if (end_ - pos_ >= n) [[likely]]
      return;
    Refill();
    if (end_ - pos_ < n && !eof_) Refill();
    // Near the end an item may take fewer bytes than asked for; Magnitude checks the rest.
    if (end_ == pos_) Truncated();
  }
  [[noreturn]] static void Truncated() {
    throw std::runtime_error("the file ends early (truncated?)");
  }
  [[gnu::noinline]] void Refill() {
    const size_t left = end_ - pos_;
    std::memmove(buffer_.data(), buffer_.data() + pos_, left);
    consumed_ += pos_;
    pos_ = 0;
    end_ = left;
    while (!eof_ && end_ < kBlock) {
      const ssize_t got = ::read(fd_, buffer_.data() + end_, kBlock - end_);
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) throw std::runtime_error(std::strerror(errno));
      if (got == 0) eof_ = true;
      end_ += static_cast<size_t>(got);
    }
  }

  int fd_;
  size_t size_ = 0;
  std::vector<unsigned char> buffer_;
  size_t pos_ = 0, end_ = 0, consumed_ = 0;
  bool eof_ = false;
};

// Column matrix of `expected` floats (any size when 0); returns its size.
size_t ReadColumn(DlibReader& in, std::vector<float>& out, size_t expected) {
  long long rows = in.Signed(8), cols = in.Signed(8);
  rows = std::llabs(rows);
  cols = std::llabs(cols);
  if (cols != 1 || rows <= 0 || (expected && static_cast<size_t>(rows) != expected) ||
      static_cast<size_t>(rows) > in.FileSize() / 4)
    throw std::runtime_error("a leaf or shape of the wrong size");
  const size_t first = out.size();
  out.resize(first + static_cast<size_t>(rows));
  for (float* v = out.data() + first; v != out.data() + out.size(); ++v) *v = in.Float();
  return static_cast<size_t>(rows);
}

// Backs the room `v` will grow into with huge pages, filled in at once. On virtual machines
// like ours each 4 KB page costs ~10 us to fault in and writing 65 MB through 4 KB pages
// ~100 ms (page walks); with 2 MB pages the leaves take a tenth of that. Only an
// optimisation: the calls may fail and nothing changes.
void Prefault(std::vector<float>& v) {
  const uintptr_t page = uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<uintptr_t>(v.data() + v.size());
  const auto end = reinterpret_cast<uintptr_t>(v.data() + v.capacity());
  const uintptr_t first = (begin + page - 1) / page * page, last = end / page * page;
  if (last <= first) return;
  ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#ifdef MADV_POPULATE_WRITE
  ::madvise(reinterpret_cast<void*>(first), last - first, MADV_POPULATE_WRITE);
#endif
}

}  // namespace

ShapeModel ShapeModel::Read(const std::string& path) {
  DlibReader in(path);
  ShapeModel model;
  if (in.Signed(4) != 1) throw std::runtime_error("not a dlib shape_predictor (version)");
  const size_t shape_size = ReadColumn(in, model.initial_shape_, 0);
  if (shape_size % 2 != 0) throw std::runtime_error("the mean shape has an odd size");

  const size_t n_cascades = in.Count(1, "number of cascades");
  std::vector<float> leaves;
  for (size_t c = 0; c < n_cascades; ++c) {
    Cascade cascade{};
    cascade.first_tree = model.trees_.size();
    cascade.n_trees = in.Count(2, "number of trees");
    for (size_t t = 0; t < cascade.n_trees; ++t) {
      Tree tree{model.splits_.size(), in.Count(6, "number of splits"), leaves.size()};
      for (size_t s = 0; s < tree.n_splits; ++s) {
        const unsigned long idx1 = in.Unsigned(), idx2 = in.Unsigned();
        if (idx1 > UINT32_MAX || idx2 > UINT32_MAX)
          throw std::runtime_error("a split's pixel index is out of range");
        model.splits_.push_back({uint32_t(idx1), uint32_t(idx2), in.Float()});
      }
      const size_t n_leaves = in.Count(4, "number of leaves");
      if (n_leaves != tree.n_splits + 1)
        throw std::runtime_error("a tree whose leaves do not match its splits");
      if (leaves.capacity() == 0) {
        // Trees are alike in a trained model: make room for all of them at once.
        const size_t estimate = n_cascades * cascade.n_trees * n_leaves * shape_size;
        leaves.reserve(std::min(estimate, in.FileSize() / 4));
        Prefault(leaves);
      }
      for (size_t l = 0; l < n_leaves; ++l) ReadColumn(in, leaves, shape_size);
      model.trees_.push_back(tree);
    }
    model.cascades_.push_back(std::move(cascade));
  }

  if (in.Unsigned() != n_cascades) throw std::runtime_error("anchors for a different cascade");
  for (Cascade& cascade : model.cascades_) {
    cascade.first_pixel = model.anchors_.size();
    cascade.n_pixels = in.Count(1, "number of feature pixels");
    for (size_t i = 0; i < cascade.n_pixels; ++i) {
      const unsigned long anchor = in.Unsigned();
      if (anchor > UINT32_MAX) throw std::runtime_error("a feature anchored to no point");
      model.anchors_.push_back(static_cast<uint32_t>(anchor));
    }
  }
  if (in.Unsigned() != n_cascades) throw std::runtime_error("offsets for a different cascade");
  for (const Cascade& cascade : model.cascades_) {
    if (in.Unsigned() != cascade.n_pixels)
      throw std::runtime_error("offsets and anchors differ in number");
    for (size_t i = 0; i < cascade.n_pixels; ++i) {
      model.dx_.push_back(in.Float());
      model.dy_.push_back(in.Float());
    }
  }
  model.n_leaf_values_ = leaves.size();
  const auto owner = std::make_shared<std::vector<float>>(std::move(leaves));
  model.leaves_ = std::shared_ptr<const float>(owner, owner->data());
  model.Prepare();
  return model;
}

void ShapeModel::Prepare() {
  // Every index in range, so that Predict needs no checks.
  const size_t n_parts = initial_shape_.size() / 2;
  if (n_parts < 2 || initial_shape_.size() % 2 != 0)
    throw std::runtime_error("a shape of fewer than two points");
  size_t next_tree = 0;
  for (const Cascade& cascade : cascades_) {
    if (cascade.first_tree != next_tree || cascade.n_trees > trees_.size() - next_tree ||
        cascade.first_pixel > anchors_.size() ||
        cascade.n_pixels > anchors_.size() - cascade.first_pixel)
      throw std::runtime_error("a cascade that does not fit the model");
    next_tree += cascade.n_trees;
    for (size_t t = cascade.first_tree; t < next_tree; ++t) {
      const Tree& tree = trees_[t];
      if (tree.first_split > splits_.size() || tree.n_splits > splits_.size() - tree.first_split ||
          tree.first_leaf > n_leaf_values_ ||
          (tree.n_splits + 1) > (n_leaf_values_ - tree.first_leaf) / initial_shape_.size())
        throw std::runtime_error("a tree that does not fit the model");
      for (size_t s = 0; s < tree.n_splits; ++s) {
        const Split& split = splits_[tree.first_split + s];
        if (split.idx1 >= cascade.n_pixels || split.idx2 >= cascade.n_pixels)
          throw std::runtime_error("a split compares a pixel the cascade does not have");
      }
    }
  }
  if (next_tree != trees_.size()) throw std::runtime_error("trees outside every cascade");
  if (dx_.size() != anchors_.size() || dy_.size() != anchors_.size())
    throw std::runtime_error("offsets and anchors differ in number");
  for (const uint32_t anchor : anchors_)
    if (anchor >= n_parts) throw std::runtime_error("a feature anchored to no point");
  // The mean shape's side of every cascade's similarity fit, once.
  double mx = 0, my = 0;
  for (size_t i = 0; i < n_parts; ++i) {
    mx += initial_shape_[2 * i];
    my += initial_shape_[2 * i + 1];
  }
  mx /= double(n_parts), my /= double(n_parts);
  centred_.clear();
  spread_ = 0;
  for (size_t i = 0; i < n_parts; ++i) {
    const double fx = initial_shape_[2 * i] - mx, fy = initial_shape_[2 * i + 1] - my;
    centred_.push_back(fx);
    centred_.push_back(fy);
    spread_ += fx * fx + fy * fy;
  }
}

namespace {

// The compiled file: a header, the small arrays in order, then (at a page boundary) the
// leaves. Native byte order and layout: it is made on the machine that reads it.
constexpr char kCompiledMagic[8] = {'R', 'T', 'S', 'M', 'O', 'D', '2', '\n'};
constexpr size_t kPage = 4096;

struct CompiledHeader {
  char magic[8];
  uint64_t source_size;
  int64_t source_mtime_ns;
  uint64_t n_shape, n_cascades, n_trees, n_splits, n_anchors, n_leaf_values;
  uint64_t leaves_offset;
};
// What identifies the source file's version: its size and modification time.
bool StampOf(const std::string& path, uint64_t* size, int64_t* mtime_ns) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return false;
  *size = static_cast<uint64_t>(st.st_size);
  *mtime_ns = int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  return true;
}

template <typename T>
void Append(std::string& out, const T* data, size_t n) {
  out.append(reinterpret_cast<const char*>(data), n * sizeof(T));
}

// Reads the arrays in order from a mapping, never past `end`.
class MappedArrays {
 public:
  MappedArrays(const char* at, const char* end) : at_(at), end_(end) {}
  template <typename T>
  bool Take(size_t n, std::vector<T>* out) {
    if (n > size_t(end_ - at_) / sizeof(T)) return false;
    out->resize(n);
    std::memcpy(out->data(), at_, n * sizeof(T));
    at_ += n * sizeof(T);
    return true;
  }

 private:
  const char* at_;
  const char* end_;
};

}  // namespace

void ShapeModel::WriteCompiled(const std::string& compiled, const std::string& source) const {
  CompiledHeader header{};
  std::memcpy(header.magic, kCompiledMagic, sizeof kCompiledMagic);
  if (!StampOf(source, &header.source_size, &header.source_mtime_ns))
    throw std::runtime_error(source + ": " + std::strerror(errno));
  header.n_shape = initial_shape_.size();
  header.n_cascades = cascades_.size();
  header.n_trees = trees_.size();
  header.n_splits = splits_.size();
  header.n_anchors = anchors_.size();
  header.n_leaf_values = n_leaf_values_;
  std::string out;
  Append(out, &header, 1);
  Append(out, initial_shape_.data(), initial_shape_.size());
  Append(out, cascades_.data(), cascades_.size());
  Append(out, anchors_.data(), anchors_.size());
  Append(out, dx_.data(), dx_.size());
  Append(out, dy_.data(), dy_.size());
  Append(out, trees_.data(), trees_.size());
  Append(out, splits_.data(), splits_.size());
  out.resize((out.size() + kPage - 1) / kPage * kPage, '\0');
  header.leaves_offset = out.size();
  std::memcpy(out.data(), &header, sizeof header);
  Append(out, leaves_.get(), n_leaf_values_);

  SafeOutput file(compiled, /*overwrite=*/true);
  {
    std::ofstream stream(file.temp_path(), std::ios::binary);
    stream.write(out.data(), std::streamsize(out.size()));
    if (!stream.flush()) throw std::runtime_error(compiled + ": cannot be written");
  }
  file.Commit();
}

std::optional<ShapeModel> ShapeModel::MapCompiled(const std::string& compiled,
                                                  const std::string& source) {
  uint64_t size = 0;
  int64_t mtime_ns = 0;
  if (!StampOf(source, &size, &mtime_ns)) return std::nullopt;
  const int fd = ::open(compiled.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  struct stat st {};
  const bool sized = ::fstat(fd, &st) == 0 && size_t(st.st_size) >= sizeof(CompiledHeader);
  const size_t length = sized ? static_cast<size_t>(st.st_size) : 0;
  void* map =
      sized ? ::mmap(nullptr, length, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0) : MAP_FAILED;
  ::close(fd);
  if (map == MAP_FAILED) return std::nullopt;
  const std::shared_ptr<const char> file(static_cast<const char*>(map), [length](const char* p) {
    ::munmap(const_cast<char*>(p), length);
  });
  CompiledHeader h;
  std::memcpy(&h, file.get(), sizeof h);
  if (std::memcmp(h.magic, kCompiledMagic, sizeof h.magic) != 0 || h.source_size != size ||
      h.source_mtime_ns != mtime_ns || h.leaves_offset % kPage != 0 || h.leaves_offset > length ||
      h.n_leaf_values != (length - h.leaves_offset) / sizeof(float) ||
      (length - h.leaves_offset) % sizeof(float) != 0)
    return std::nullopt;
  ShapeModel model;
  MappedArrays in(file.get() + sizeof h, file.get() + h.leaves_offset);
  if (!in.Take(h.n_shape, &model.initial_shape_) || !in.Take(h.n_cascades, &model.cascades_) ||
      !in.Take(h.n_anchors, &model.anchors_) || !in.Take(h.n_anchors, &model.dx_) ||
      !in.Take(h.n_anchors, &model.dy_) || !in.Take(h.n_trees, &model.trees_) ||
      !in.Take(h.n_splits, &model.splits_))
    return std::nullopt;
  model.n_leaf_values_ = h.n_leaf_values;
  model.leaves_ = std::shared_ptr<const float>(
      file, reinterpret_cast<const float*>(file.get() + h.leaves_offset));
  try {
    model.Prepare();
  } catch (const std::runtime_error&) {
    return std::nullopt;
  }
  return model;
}

ShapeModel ShapeModel::Load(const std::string& path, const std::string& compiled) {
  if (!compiled.empty())
    if (auto model = MapCompiled(compiled, path)) return std::move(*model);
  return Read(path);
}

Points ShapeModel::Predict(const cv::Mat& gray, const cv::Rect& box) const {
  return PredictFrom(gray, box, initial_shape_);
}

Points ShapeModel::Predict(const cv::Mat& gray, const cv::Rect& box, const Points& start) const {
  if (start.size() != initial_shape_.size() / 2 || CountKnown(start) != int(start.size()))
    return Predict(gray, box);
  const double width = std::max(1, box.width - 1), height = std::max(1, box.height - 1);
  std::vector<float> shape;
  for (const auto& p : start) {
    shape.push_back(float((p.x - box.x) / width));
    shape.push_back(float((p.y - box.y) / height));
  }
  return PredictFrom(gray, box, std::move(shape));
}

Points ShapeModel::PredictFrom(const cv::Mat& gray, const cv::Rect& box,
                               std::vector<float> shape) const {
  CV_Assert(gray.type() == CV_8UC1);
  // dlib maps the unit square onto the box's corner pixels: (0,0) to (left, top) and (1,1)
  // to (right, bottom), right = x + width - 1.
  const double left = box.x, top = box.y;
  const double width = box.width - 1, height = box.height - 1;
  const size_t n = initial_shape_.size() / 2;

  std::vector<float> features;
  std::vector<const float*> leaves;
  for (const Cascade& cascade : cascades_) {
    // The similarity taking the mean shape to the current one (least squares: Umeyama's
    // rotation and scale, which in 2-D has this closed form), in double, then as float.
    double mtx = 0, mty = 0;
    for (size_t i = 0; i < n; ++i) {
      mtx += shape[2 * i];
      mty += shape[2 * i + 1];
    }
    mtx /= double(n), mty /= double(n);
    const double sigma = spread_;
    double a = 0, b = 0, c = 0, d = 0;
    for (size_t i = 0; i < n; ++i) {
      const double fx = centred_[2 * i], fy = centred_[2 * i + 1];
      const double tx = shape[2 * i] - mtx, ty = shape[2 * i + 1] - mty;
      a += tx * fx, b += tx * fy, c += ty * fx, d += ty * fy;
    }
    const double p = sigma > 0 ? (a + d) / sigma : 1, q = sigma > 0 ? (c - b) / sigma : 0;
    const float m00 = float(p), m01 = float(-q), m10 = float(q), m11 = float(p);

    features.resize(cascade.n_pixels);
    for (size_t i = 0; i < features.size(); ++i) {
      const size_t pixel = cascade.first_pixel + i;
      const uint32_t k = anchors_[pixel];
      const float dx = dx_[pixel], dy = dy_[pixel];
      const float ux = m00 * dx + m01 * dy + shape[2 * k];
      const float uy = m10 * dx + m11 * dy + shape[2 * k + 1];
      const double x = std::floor(left + width * double(ux) + 0.5);
      const double y = std::floor(top + height * double(uy) + 0.5);
      features[i] = x >= 0 && y >= 0 && x < gray.cols && y < gray.rows
                        ? float(gray.at<unsigned char>(int(y), int(x)))
                        : 0.0f;
    }
    // The cascade's trees all read the same features: find every tree's leaf first, then
    // add them up while fetching the leaves ahead (they are scattered over 65 MB, and the
    // fetches, not the additions, are what this costs).
    leaves.resize(cascade.n_trees);
    for (size_t t = 0; t < cascade.n_trees; ++t) {
      const Tree& tree = trees_[cascade.first_tree + t];
      const Split* splits = splits_.data() + tree.first_split;
      size_t node = 0;
      while (node < tree.n_splits) {
        const Split& s = splits[node];
        node = features[s.idx1] - features[s.idx2] > s.thresh ? 2 * node + 1 : 2 * node + 2;
      }
      leaves[t] = leaves_.get() + tree.first_leaf + (node - tree.n_splits) * 2 * n;
    }
    constexpr size_t kAhead = 6;
    const size_t bytes = 2 * n * sizeof(float);
    for (size_t t = 0; t < cascade.n_trees; ++t) {
      if (t + kAhead < cascade.n_trees)
        for (size_t at = 0; at < bytes; at += 64)
          __builtin_prefetch(reinterpret_cast<const char*>(leaves[t + kAhead]) + at);
      const float* leaf = leaves[t];
      for (size_t j = 0; j < 2 * n; ++j) shape[j] += leaf[j];
    }
  }
  Points points;
  points.reserve(n);
  for (size_t i = 0; i < n; ++i)
    points.emplace_back(left + width * double(shape[2 * i]),
                        top + height * double(shape[2 * i + 1]));
  return points;
}

}  // namespace retarget

#include "media/media_url.h"

#include <fmt/format.h>

extern "C" {
#include <libavdevice/avdevice.h>
}

#include <sys/stat.h>

#include <mutex>
#include <vector>

#include "base/error.h"

namespace retarget {
namespace {

// The part before "://" or ":" of a URL FFmpeg knows by its protocol; empty for a path.
std::string ProtocolOf(const std::string& url) {
  const size_t colon = url.find(':');
  if (colon == std::string::npos || colon < 2) return "";  // "C:" or none
  for (size_t i = 0; i < colon; ++i)
    if (!std::isalnum(static_cast<unsigned char>(url[i])) && url[i] != '+' && url[i] != '-')
      return "";
  return url.substr(0, colon);
}

bool IsDeviceCategory(const AVClass* of) {
  if (!of) return false;
  switch (of->category) {
    case AV_CLASS_CATEGORY_DEVICE_VIDEO_INPUT:
    case AV_CLASS_CATEGORY_DEVICE_AUDIO_INPUT:
    case AV_CLASS_CATEGORY_DEVICE_INPUT:
    case AV_CLASS_CATEGORY_DEVICE_VIDEO_OUTPUT:
    case AV_CLASS_CATEGORY_DEVICE_AUDIO_OUTPUT:
    case AV_CLASS_CATEGORY_DEVICE_OUTPUT:
      return true;
    default:
      return false;
  }
}

bool IsDeviceFormat(const std::string& format) {
  if (format.empty()) return false;
  RegisterDevices();
  const AVInputFormat* input = av_find_input_format(format.c_str());
  return input && IsDeviceCategory(input->priv_class);
}

bool IsDeviceOutputFormat(const std::string& format) {
  if (format.empty()) return false;
  RegisterDevices();
  const AVOutputFormat* output = av_guess_format(format.c_str(), nullptr, nullptr);
  return output && IsDeviceCategory(output->priv_class);
}

// The path a local url names: "file:" taken off.
std::string LocalPathOf(const std::string& url) {
  return ProtocolOf(url) == "file" ? url.substr(5) : url;
}

}  // namespace

std::string FfmpegUrl(const std::string& url) { return url == "-" ? "pipe:0" : url; }

bool IsLocalFile(const InputSpec& spec) {
  if (spec.url == "-" || IsDeviceFormat(spec.format)) return false;
  const std::string protocol = ProtocolOf(spec.url);
  if (!protocol.empty() && protocol != "file") return false;
  const std::string path = LocalPathOf(spec.url);
  struct stat st {};
  // A path that does not exist is a file not found, said by the open.
  return ::stat(path.c_str(), &st) != 0 || S_ISREG(st.st_mode) || S_ISDIR(st.st_mode);
}

bool IsLiveInput(const InputSpec& spec) { return !IsLocalFile(spec); }

std::string FfmpegOutputUrl(const std::string& url) { return url == "-" ? "pipe:1" : url; }

bool IsLocalOutput(const std::string& url, const std::string& format) {
  if (url == "-" || IsDeviceOutputFormat(format)) return false;
  const std::string protocol = ProtocolOf(url);
  return protocol.empty() || protocol == "file";
}

std::string OutputFormatProblem(const std::string& url, const std::string& format) {
  RegisterDevices();
  if (!format.empty())
    return av_guess_format(format.c_str(), nullptr, nullptr)
               ? ""
               : "--output-format " + format + ": FFmpeg has no such container or device";
  if (av_guess_format(nullptr, url.c_str(), nullptr)) return "";
  return url +
         ": no container for this name (use .mp4, .mkv or .mov, or name one with "
         "--output-format: mpegts, flv, nut, matroska, v4l2)";
}

void RegisterDevices() {
  static std::once_flag once;
  std::call_once(once, [] { avdevice_register_all(); });
}

bool MediaInterrupt::Stalling() const {
  return armed_ && std::chrono::duration<double>(std::chrono::steady_clock::now() - last_).count() >
                       timeout_s_;
}

int MediaInterrupt::Poll(void* self) {
  const auto* interrupt = static_cast<const MediaInterrupt*>(self);
  if (interrupt->cancelled()) return 1;
  if (interrupt->Stalling()) interrupt->stalled_ = true;
  return interrupt->stalled_;
}

namespace av {

InputPtr OpenInput(const InputSpec& spec, MediaInterrupt* interrupt) {
  if (IsLocalFile(spec) && spec.format.empty() && spec.options.empty())
    return OpenInput(LocalPathOf(spec.url));
  const std::string url = FfmpegUrl(spec.url);
  const AVInputFormat* format = nullptr;
  if (!spec.format.empty()) {
    RegisterDevices();
    format = av_find_input_format(spec.format.c_str());
    if (!format)
      throw ConfigError(
          fmt::format("--input-format {}: FFmpeg has no such input format or device", spec.format));
  }
  AVDictionary* options = nullptr;
  for (const auto& [key, value] : spec.options)
    av_dict_set(&options, key.c_str(), value.c_str(), 0);
  AVFormatContext* raw = avformat_alloc_context();
  if (!raw) throw RunError("avformat_alloc_context: out of memory");
  if (interrupt) raw->interrupt_callback = interrupt->callback();
  const int rc = avformat_open_input(&raw, url.c_str(), format, &options);
  std::vector<std::string> unused;
  for (const AVDictionaryEntry* e = nullptr;
       (e = av_dict_get(options, "", e, AV_DICT_IGNORE_SUFFIX));)
    unused.push_back(e->key);
  av_dict_free(&options);
  if (rc < 0) {
    if (interrupt && interrupt->cancelled()) throw Interrupted("interrupted");
    throw RunError(fmt::format("{}: cannot open: {}", spec.url, ErrorText(rc)));
  }
  InputPtr input(raw);
  if (!unused.empty())
    throw ConfigError(fmt::format("--input-option {}: not an option of {}", unused.front(),
                                  input->iformat->name));
  if (interrupt) interrupt->Arm();
  const int info = avformat_find_stream_info(input.get(), nullptr);
  if (info < 0) {
    if (interrupt && interrupt->cancelled()) throw Interrupted("interrupted");
    throw RunError(spec.url + ": cannot read stream information: " + ErrorText(info));
  }
  return input;
}

}  // namespace av
}  // namespace retarget

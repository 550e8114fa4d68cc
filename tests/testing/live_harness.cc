#include "tests/testing/live_harness.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>
#include <algorithm>
#include <thread>

#include "base/statistics.h"
#include "media/av_util.h"
#include "media/video_reader.h"
#include "media/video_writer.h"

extern char** environ;

namespace retarget::testing {
namespace {

constexpr int kCounterBits = 12;
// Blocks across: start (white), the bits, end (black).
constexpr int kBlocks = kCounterBits + 2;

int BlockSize(const cv::Mat& bgr) { return std::max(8, bgr.cols / 64); }

cv::Rect Block(const cv::Mat& bgr, int i) {
  const int s = BlockSize(bgr);
  return {i * s, 0, s, s};
}

}  // namespace

void StampCounter(cv::Mat& bgr, int counter) {
  for (int i = 0; i < kBlocks; ++i) {
    const bool white = i == 0 || (i <= kCounterBits && ((counter >> (i - 1)) & 1));
    cv::rectangle(bgr, Block(bgr, i), cv::Scalar::all(white ? 235 : 16), cv::FILLED);
  }
}

int ReadCounter(const cv::Mat& bgr) {
  if (bgr.empty() || kBlocks * BlockSize(bgr) > bgr.cols) return -1;
  auto level = [&](int i) {
    cv::Rect r = Block(bgr, i);
    const int m = r.width / 4;  // the block's middle: edges blur
    return cv::mean(bgr(cv::Rect(r.x + m, r.y + m, r.width - 2 * m, r.height - 2 * m)))[1];
  };
  const double white = level(0), black = level(kBlocks - 1);
  if (white - black < 100) return -1;
  const double threshold = (white + black) / 2;
  int counter = 0;
  for (int b = 0; b < kCounterBits; ++b) {
    const double v = level(b + 1);
    if (std::abs(v - threshold) < 0.25 * (white - black)) return -1;  // neither
    if (v > threshold) counter |= 1 << b;
  }
  return counter;
}

StampedClip WriteStampedClip(const std::string& source, const std::string& path, int max_frames,
                             cv::Size size) {
  VideoReader reader(source, {});
  StreamInfo info = reader.info();
  const cv::Size in(info.width, info.height);
  if (!size.empty()) info.width = size.width, info.height = size.height;
  info.sample_aspect = {1, 1};
  VideoWriterOptions options;
  options.format = "mpegts";
  options.zero_latency = true;
  options.audio = AudioMode::kNone;
  options.crf = 18;
  VideoWriter writer(path, path, info, options, [](const std::string&) {});
  DecodedFrame frame;
  StampedClip clip{path, 0, info.frame_rate.valid() ? info.frame_rate.value() : 30.0};
  while (clip.frames < max_frames && reader.Read(&frame)) {
    cv::Mat picture = frame.bgr;
    if (!size.empty()) {
      const double scale = std::min(double(size.width) / in.width, double(size.height) / in.height);
      cv::Mat scaled;
      cv::resize(picture, scaled, cv::Size(int(in.width * scale) & ~1, int(in.height * scale) & ~1),
                 0, 0, cv::INTER_LINEAR);
      picture = cv::Mat(size, CV_8UC3, cv::Scalar::all(40));
      scaled.copyTo(picture(cv::Rect((size.width - scaled.cols) / 2,
                                     (size.height - scaled.rows) / 2, scaled.cols, scaled.rows)));
    } else {
      picture = picture.clone();
    }
    StampCounter(picture, clip.frames);
    writer.Write(picture, frame.pts, frame.duration);
    ++clip.frames;
  }
  writer.Finish();
  return clip;
}

Child::Child(const std::vector<std::string>& argv, const std::string& log) {
  std::vector<std::string> args = argv;
  std::vector<char*> raw;
  for (auto& a : args) raw.push_back(a.data());
  raw.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  if (!log.empty()) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                     O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  }
  pid_t pid = -1;
  if (posix_spawnp(&pid, raw[0], &actions, nullptr, raw.data(), environ) == 0) pid_ = pid;
  posix_spawn_file_actions_destroy(&actions);
}

Child::~Child() {
  if (pid_ > 0 && !ended_) {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
}

int Child::Wait(double timeout_s) {
  if (pid_ <= 0) return -1;
  const auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (!ended_) {
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      ended_ = true;
      status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      break;
    }
    if (Clock::now() > until) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return status_;
}

void Child::Signal(int sig) {
  if (pid_ > 0 && !ended_) ::kill(pid_, sig);
}

SendLog SendInRealTime(const StampedClip& clip, const std::string& url, double connect_timeout_s,
                       SendOptions send) {
  SendLog log;
  try {
    av::InputPtr input = av::OpenInput(clip.path);
    AVFormatContext* raw = nullptr;
    av::Check(avformat_alloc_output_context2(&raw, nullptr, "mpegts", url.c_str()), "mpegts");
    std::unique_ptr<AVFormatContext, void (*)(AVFormatContext*)> out(raw, [](AVFormatContext* c) {
      if (c->pb) avio_closep(&c->pb);
      avformat_free_context(c);
    });
    const int video = av_find_best_stream(input.get(), AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
    av::Check(video, "no video stream in " + clip.path);
    AVStream* in_stream = input->streams[video];
    AVStream* out_stream = avformat_new_stream(out.get(), nullptr);
    av::Check(avcodec_parameters_copy(out_stream->codecpar, in_stream->codecpar), "codecpar");
    out_stream->time_base = in_stream->time_base;
    const auto give_up = Clock::now() + std::chrono::duration<double>(connect_timeout_s);
    int rc = 0;
    while ((rc = avio_open(&out->pb, url.c_str(), AVIO_FLAG_WRITE)) < 0) {
      if (Clock::now() > give_up) av::Check(rc, "connecting to " + url);
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    out->flags |= AVFMT_FLAG_FLUSH_PACKETS;
    av::Check(avformat_write_header(out.get(), nullptr), "mpegts header");
    av::PacketPtr packet = av::NewPacket();
    int64_t first_dts = AV_NOPTS_VALUE;
    Clock::time_point start;
    while (av_read_frame(input.get(), packet.get()) >= 0) {
      if (send.frames >= 0 && static_cast<int>(log.sent.size()) >= send.frames) break;
      if (packet->stream_index != video) {
        av_packet_unref(packet.get());
        continue;
      }
      const int64_t dts = packet->dts != AV_NOPTS_VALUE ? packet->dts : packet->pts;
      if (first_dts == AV_NOPTS_VALUE) first_dts = dts, start = Clock::now();
      std::this_thread::sleep_until(
          start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                      double(dts - first_dts) * av_q2d(in_stream->time_base))));
      av_packet_rescale_ts(packet.get(), in_stream->time_base, out_stream->time_base);
      packet->stream_index = out_stream->index;
      av::Check(av_write_frame(out.get(), packet.get()), "sending");
      avio_flush(out->pb);
      log.sent.push_back(Clock::now());
      av_packet_unref(packet.get());
    }
    if (send.hold_s > 0)  // a stalled sender: connected, silent
      std::this_thread::sleep_for(std::chrono::duration<double>(send.hold_s));
    av_write_trailer(out.get());
  } catch (const std::exception& e) {
    log.error = e.what();
  }
  log.done = Clock::now();
  return log;
}

ReceiveLog ReceiveStream(const std::string& listen_url, double timeout_s) {
  ReceiveLog log;
  try {
    VideoReaderOptions options;
    options.format = "mpegts";
    options.format_options = {{"listen_timeout", fmt::format("{}", int(timeout_s * 1000))},
                              {"fpsprobesize", "3"}};
    options.stall_timeout_s = timeout_s;
    VideoReader reader(listen_url, options);
    DecodedFrame frame;
    while (reader.Read(&frame)) {
      const auto now = Clock::now();
      ++log.frames;
      const int counter = ReadCounter(frame.bgr);
      if (counter < 0)
        ++log.unreadable;
      else
        log.arrived.emplace(counter, now);
    }
  } catch (const std::exception& e) {
    log.error = e.what();
  }
  log.ended = Clock::now();
  return log;
}

LatencyReport Compare(const SendLog& sent, const ReceiveLog& received, Clock::time_point ended) {
  LatencyReport report;
  report.sent = static_cast<int>(sent.sent.size());
  std::vector<double> latencies;
  for (const auto& [counter, at] : received.arrived)
    if (counter >= 0 && counter < report.sent)
      latencies.push_back(std::chrono::duration<double>(at - sent.sent[counter]).count());
  report.received = static_cast<int>(latencies.size());
  if (!latencies.empty()) {
    std::sort(latencies.begin(), latencies.end());
    report.median_s = latencies[latencies.size() / 2];
    report.p95_s =
        latencies[std::min(latencies.size() - 1, size_t(0.95 * double(latencies.size())))];
  }
  if (!sent.sent.empty())
    report.end_after_sender_s = std::chrono::duration<double>(ended - sent.sent.back()).count();
  return report;
}

std::string ListenUrl(int port) { return fmt::format("tcp://127.0.0.1:{}?listen=1", port); }
std::string ConnectUrl(int port) { return fmt::format("tcp://127.0.0.1:{}", port); }

int FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof addr;
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0)
    port = ntohs(addr.sin_port);
  ::close(fd);
  return port;
}

}  // namespace retarget::testing

// The input's audio streams carried into an output being muxed: copied packet for packet
// (timestamps and start offsets kept), or re-encoded to AAC where the output container
// cannot hold the codec. Reads a file with its own demuxer, so the video pipeline never sees
// audio; a live input's packets come from the video reader's demuxer (LivePackets). Any
// audio trouble disables the audio with a warning; it never fails the video.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "media/av_util.h"
#include "media/live_packets.h"

namespace retarget {

enum class AudioMode { kCopy, kAac, kNone };

class AudioRemux {
 public:
  using Warn = std::function<void(const std::string&)>;

  // Opens `input_path` and adds one output stream per usable audio stream to `output`
  // (before its header is written). Failures become warnings and leave fewer streams.
  AudioRemux(const std::string& input_path, AVFormatContext* output, AudioMode mode,
             int aac_bitrate_kbps, Warn warn);
  // The audio of a live input, whose reader is open and hands its packets to `feed`.
  AudioRemux(std::shared_ptr<LivePackets> feed, AVFormatContext* output, AudioMode mode,
             int aac_bitrate_kbps, Warn warn);
  ~AudioRemux();

  int stream_count() const { return static_cast<int>(tracks_.size()); }
  std::string Describe() const;  // "2 audio streams: aac copied, pcm_s16le to AAC"

  // Writes the audio that plays before `seconds` (plus a small lead) to the output.
  void WriteUntil(double seconds);
  // Writes the rest and flushes the re-encoders.
  void Finish();

 private:
  struct Track;
  // One output stream per usable audio stream of `input`.
  void AddTracks(const AVFormatContext* input, AudioMode mode, int aac_bitrate_kbps);
  bool ReadPacket();  // the next packet into packet_, from the file or the feed
  void Pump(double limit_s);
  void Disable(const std::string& why);

  std::string input_path_;
  AVFormatContext* output_;
  Warn warn_;
  av::InputPtr input_;
  std::shared_ptr<LivePackets> feed_;
  av::PacketPtr packet_ = av::NewPacket();
  bool holding_ = false;  // packet_ holds a packet read ahead of the limit
  bool ended_ = false;
  bool disabled_ = false;
  std::vector<std::unique_ptr<Track>> tracks_;
  std::vector<int> track_of_input_;  // input stream index -> track, -1 when unused
};

}  // namespace retarget

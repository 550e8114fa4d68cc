# retarget stage configuration. Every key, with its default and what it does.
# Use with --config FILE, or override single keys with --set section.key=value.

run:
  threaded: true   # run each stage on its own thread (false: everything on one thread)
  queue_frames: 4  # frames buffered between two stages

decode:
  threads: 0             # decoder threads, 0 = automatic
  max_megapixels: 40.0   # frames larger than this are refused
  strict: false          # stop at the first decode error instead of concealing it
  max_error_rate: 0.667  # share of damaged frames above which the run fails

encode:
  codec: libx264           # video encoder: H.264 that plays everywhere, or lossless FFV1 (.mkv) (libx264, ffv1)
  crf: 18                  # x264 constant rate factor: lower is better and larger, 0 = lossless
  preset: veryfast         # x264 speed/size trade-off (ultrafast, superfast, veryfast, faster, fast, medium, slow, slower, veryslow)
  threads: 0               # encoder threads, 0 = automatic
  audio: copy              # audio streams: copied (AAC where the container needs it), all AAC, or none (copy, aac, none)
  audio_bitrate_kbps: 192  # AAC bit rate when audio is re-encoded
  faststart: true          # MP4/MOV: put the index first so the file plays while it loads

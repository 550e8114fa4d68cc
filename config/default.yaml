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

synthesize:
  max_sources: 4        # rig photos blended into each face
  cull_backfaces: true  # leave out triangles turned away from the camera
  pose_floor_deg: 2.0   # pose weights are 1 / (angle^power + floor^power)
  pose_power: 2.0       # how fast a photo's weight falls with its angle to the target (paper: 2)

composite:
  mode: feather          # how the face edge blends: soft alpha edge, or Poisson (gradient) blending (feather, poisson)
  feather_px: 12         # width of the soft edge inside the face outline
  color_correct: true    # match the face's low-frequency colour to the reference face under it
  color_sigma_frac: 0.2  # blur of the lighting match, as a share of the face size

encode:
  codec: libx264           # video encoder: H.264 that plays everywhere, or lossless FFV1 (.mkv) (libx264, ffv1)
  crf: 18                  # x264 constant rate factor: lower is better and larger, 0 = lossless
  preset: veryfast         # x264 speed/size trade-off (ultrafast, superfast, veryfast, faster, fast, medium, slow, slower, veryslow)
  threads: 0               # encoder threads, 0 = automatic
  audio: copy              # audio streams: copied (AAC where the container needs it), all AAC, or none (copy, aac, none)
  audio_bitrate_kbps: 192  # AAC bit rate when audio is re-encoded
  faststart: true          # MP4/MOV: put the index first so the file plays while it loads

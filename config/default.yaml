# retarget stage configuration. Every key, with its default and what it does.
# Use with --config FILE, or override single keys with --set section.key=value.

run:
  threaded: true   # run the stages on threads of their own (a light one on the next one's; false: everything on one thread)
  queue_frames: 1  # frames buffered between two stages

decode:
  threads: 0             # decoder threads, 0 = one per four cores (the encoder and the stages fill the rest)
  max_megapixels: 40.0   # frames larger than this are refused
  strict: false          # stop at the first decode error instead of concealing it
  max_error_rate: 0.667  # share of damaged frames above which the run fails

track:
  redetect_every: 30    # frames between face detections while a face is tracked
  predict_every: 2      # frames between landmark predictions while the optical flow holds (the flow carries the points between them)
  detect_max_side: 640  # frames are scaled down to this longer side to look for faces
  klt_window_px: 21     # optical flow window
  klt_levels: 3         # optical flow pyramid levels
  flow_face_px: 160     # larger faces are followed by optical flow on a copy scaled to this face width
  flow_check_px: 1.0    # forward-backward flow error above which a point's flow is not trusted
  detector_pull: 0.2    # share of the way from the flow to the landmark detector's point per frame (lower: steadier, higher: follows the detector more closely)
  agree_frac: 0.04      # flow and detector agree within this share of the face size
  max_shape_error: 0.2  # a shape further than this share of the face size from a face is lost
  face: largest         # which face a track starts on when several are seen (largest, centre, leftmost, rightmost)
  on_lost: hold         # a frame without a face: hold the last face, copy the frame unchanged, or fail (hold, passthrough, fail)

fit:
  mode: relative             # expression as the performer's motion from their own rest face (the performer is not the subject), or the points themselves (self-reenactment) (relative, absolute)
  rest: auto                 # relative mode: the performer's rest from the whole clip (a first pass), or online as the frames come (one pass); auto: clip for a file, online for a live input (auto, clip, online)
  loss: huber                # robust loss against tracker outliers (huber, cauchy, none)
  loss_px: 2.0               # distance where the robust loss starts to discount a point
  pose_smoothing: 1.5        # pull of a still head's pose toward the previous frame's (a delay of about this many frames), eased as the head moves faster than a tracker's jitter
  expression_smoothing: 1.0  # pull of the expression weights toward the previous frame's; delays by about this many frames
  max_extrapolation: 0.2     # expression weights may go this far beyond [0, 1]
  motion_gain: 1.0           # share of the performer's motion that no rig photo shows (a wider mouth, a blink) carried over as motion of the points; 0: the rig's expressions only
  jaw_weight: 0.2            # weight of the jaw-line points (they slide along the silhouette) in the expression fit
  max_iterations: 25         # solver iterations per frame

synthesize:
  max_sources: 4        # rig photos blended into each face (a photo fades in and out of them)
  cull_backfaces: true  # leave out triangles turned away from the camera
  pose_floor_deg: 2.0   # pose weights are 1 / (angle^power + floor^power)
  pose_power: 2.0       # how fast a photo's weight falls with its angle to the target (paper: 2)
  gaze: follow          # the subject's irises look where the performer's do (follow), or as in the rig's photos (keep) (follow, keep)

composite:
  mode: feather            # how the face edge blends: soft alpha edge, or Poisson (gradient) blending (feather, poisson)
  feather_frac: 0.2        # width of the soft edge inside the face outline, a share of the eyes' distance
  color_correct: true      # take the performer's skin tone and shading (the subject's detail stays)
  color_sigma_frac: 0.2    # size of the tone and shading taken from the performer, a share of the eyes' distance (finer detail stays the subject's)
  match_grain: true        # match the face's sharpness and grain to the performer's skin
  occlusion: true          # keep the frame where something far from the performer's skin colour covers it
  occlusion_sigmas: 4.0    # distance from the performer's skin colour, in spreads, that counts as cover
  glasses: keep            # the performer's glasses (with occlusion): their frames kept whole over the face, or left out of it; either way the lenses show the subject's eyes (keep, remove)
  temporal_smoothing: 4.0  # video: the tone's statistics follow the frames with a delay of about this many frames (no flicker)
  fade_frames: 6           # video: frames over which the face fades back in after frames without one

encode:
  codec: libx264           # video encoder: H.264 that plays everywhere, or lossless FFV1 (.mkv) (libx264, ffv1)
  crf: 18                  # x264 constant rate factor: lower is better and larger, 0 = lossless
  preset: veryfast         # x264 speed/size trade-off (ultrafast, superfast, veryfast, faster, fast, medium, slow, slower, veryslow)
  threads: 0               # encoder threads, 0 = automatic
  audio: copy              # audio streams: copied (AAC where the container needs it), all AAC, or none (copy, aac, none)
  audio_bitrate_kbps: 192  # AAC bit rate when audio is re-encoded
  faststart: true          # MP4/MOV: put the index first so the file plays while it loads

# Bounds of the frame-accuracy regression suite (tests/regression/regression_test.cc), one
# entry per run, set with margin above what the suite measured when they were introduced
# (in brackets). point_rms_px: synthesized points vs the subject's true points; pose_deg:
# mean |error| of yaw, pitch and roll; face_psnr_db / face_ssim: the output face against the
# true output frame, inside the face outline; jitter_px: RMS frame-to-frame change of the
# point error.
# self_exact is the theory's case (docs/quality.md: < 0.05 px for exact orthographic points).
self_exact:        {point_rms_px: 0.05, pose_deg: 1.0, face_psnr_db: 30.0, face_ssim: 0.95, jitter_px: 0.05}
# [6.0 px, 2.8 deg, 19.4 dB, 0.77, 0.77 px]
cross_tracker:     {point_rms_px: 9.0, pose_deg: 5.0, face_psnr_db: 17.0, face_ssim: 0.70, jitter_px: 1.2}
# [4.8 px, 3.7 deg, 19.7 dB, 0.78, 0.74 px]
expression_track:  {point_rms_px: 7.5, pose_deg: 6.0, face_psnr_db: 17.0, face_ssim: 0.70, jitter_px: 1.2}
# [5.4 px, 4.1 deg, 19.8 dB, 0.79, 0.58 px]
face_leaves:       {point_rms_px: 8.0, pose_deg: 6.5, face_psnr_db: 17.0, face_ssim: 0.70, jitter_px: 1.0}
# The performer's rest found in the clip: one starting with a broad smile [5.3 px, 2.2 deg,
# 19.3 dB, 0.78, 0.46 px], one talking, the mouth opening three times a second (the built-in
# tracker follows the generated mouth at about two thirds of its amplitude, which the truth
# does not) [8.4 px, 2.8 deg, 17.3 dB, 0.74, 1.02 px].
starts_smiling:    {point_rms_px: 7.0, pose_deg: 4.0, face_psnr_db: 17.0, face_ssim: 0.70, jitter_px: 0.8}
talking:           {point_rms_px: 10.5, pose_deg: 4.5, face_psnr_db: 15.5, face_ssim: 0.66, jitter_px: 1.5}
# The same two with the rest found online (fit.rest: online, one pass), held to the same
# bounds [6.2 px, 2.7 deg, 19.3 dB, 0.79, 0.70 px against the clip's rest's 6.0 px, 2.7 deg,
# 19.4 dB, 0.79, 0.70 px; talking 6.3 px, 2.7 deg, 19.3 dB, 0.79, 0.69 px against 6.4 px,
# 2.7 deg, 19.3 dB, 0.78, 0.71 px].
online_starts_smiling: {point_rms_px: 7.0, pose_deg: 4.0, face_psnr_db: 17.0, face_ssim: 0.70, jitter_px: 0.8}
online_talking:        {point_rms_px: 10.5, pose_deg: 4.5, face_psnr_db: 15.5, face_ssim: 0.66, jitter_px: 1.5}
# A head turning to 45 degrees, the built-in tracker: its far jaw hidden past about 30
# [6.9 px (jaw line 10.1), 4.1 deg, 18.9 dB, 0.74, 0.48 px].
turned_head:       {point_rms_px: 9.5, pose_deg: 6.5, face_psnr_db: 17.0, face_ssim: 0.68, jitter_px: 1.0}
# A head turning to 50 degrees [7.1 px (jaw line 10.0), 5.2 deg, 18.8 dB, 0.73, 1.15 px]; to
# 40 with another person at the frame's right edge, 480x270, the track started on the centre
# face, every frame "ok" [6.8 px, 3.8 deg, 18.8 dB, 0.74, 0.41 px; sliding onto the other
# person would put the points some 200 px off].
turned_50:         {point_rms_px: 9.5, pose_deg: 7.5, face_psnr_db: 17.0, face_ssim: 0.67, jitter_px: 2.0}
two_faces:         {point_rms_px: 9.0, pose_deg: 6.0, face_psnr_db: 17.0, face_ssim: 0.68, jitter_px: 1.0}
# The performer blinks fully, raises and knits the brows (ExpressionPath::kBlinking), given as
# exact points: dlib reads the generated shut eye as open, its upper lid sliding onto the brow
# [8.3 px, 0.4 deg, 19.4 dB, 0.77, 0.31 px]. shut_eyes_ssim: the eyes' boxes where the
# truth's are shut [0.366; the same run with the eyes held open: 0.254, which must fail].
# knit: the brows' inner ends' distance against the truth's [correlation 0.992, amplitude
# 0.905]. Through the tracker dlib reads the generated knit against the truth (-0.63): not
# bounded there.
blinks_exact:      {point_rms_px: 11.0, pose_deg: 2.0, face_psnr_db: 17.0, face_ssim: 0.70, jitter_px: 0.8, shut_eyes_ssim: 0.31, knit_corr: 0.85, knit_amp_min: 0.7, knit_amp_max: 1.3}
# The performer looks about and raises the brows without blinking (kLookingAbout), the
# built-in tracker [8.3 px, 3.3 deg, 19.4 dB, 0.81, 0.38 px]. The gaze in the report against
# the truth's along the eyes [correlation 0.964, amplitude 1.12]: the truth is the irises'
# move in the head frame, the report's reading the iris between the eye's corners in the
# image, which the head's turn (+-15 degrees) moves too, as it moves the subject's drawn at
# the same pose.
gaze_tracker:      {point_rms_px: 11.0, pose_deg: 5.0, face_psnr_db: 17.0, face_ssim: 0.70, jitter_px: 1.2, gaze_corr: 0.75, gaze_amp_min: 0.8, gaze_amp_max: 1.6}
# A subject from one frontal neutral photo, the built-in tracker, turning to +-20 degrees
# [6.4 px (jaw line 10.1), 3.7 deg, 19.7 dB, 0.80, 0.91 px]; the same clip from two neutral
# photos at yaw -20 and +20 measures 19.8 dB, and the portrait must stay within 2 dB of it.
one_portrait:      {point_rms_px: 8.5, pose_deg: 5.5, face_psnr_db: 17.0, face_ssim: 0.70, jitter_px: 1.3}
# A head held at 60 degrees (+-5) from its first frame, the rig's photos at +-20: dlib's
# detector never finds it; the track starts from the CNN detector (YuNet) and its five points,
# the cascade started from the mean face posed by them [11.2 px (jaw line 12.5), 10.5 deg,
# 18.3 dB, 0.73, 0.50 px; started from dlib's frontal mean shape instead: 26.7 px, 26.3 deg,
# 18.5 dB, 0.65, 0.95 px].
held_60:           {point_rms_px: 14.0, pose_deg: 13.0, face_psnr_db: 17.0, face_ssim: 0.68, jitter_px: 0.9}

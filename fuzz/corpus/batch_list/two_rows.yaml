jobs:
  - {input: clips/a.mp4, rig: subject, output: out/a.mp4}
  - input: clips/b.mp4
    rig: subject

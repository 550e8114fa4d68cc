jobs:
  - {input: clipsubject, output: out/a.mp4}
  - i™™™™™™™™nput: clips/b.mp4
    rig: subject

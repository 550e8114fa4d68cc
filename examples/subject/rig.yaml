# A generated subject (tests/testing/face_generator.cc); regenerate with scripts/make-example
version: 1
scheme: ibug68
points_origin: 0
triangles: auto
expressions: [neutral, smile, open]
images:
  - {file: neutral_left.png, expression: neutral}
  - {file: neutral_front.png, expression: neutral}
  - {file: neutral_right.png, expression: neutral}
  - {file: smile_left.png, expression: smile}
  - {file: smile_right.png, expression: smile}
  - {file: open_left.png, expression: open}
  - {file: open_right.png, expression: open}

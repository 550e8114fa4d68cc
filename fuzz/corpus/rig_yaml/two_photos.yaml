version: 1
scheme: ibug68
points_origin: 0
expressions: [neutral]
images:
  - {file: neutral_left.png, expression: neutral, points: neutral_left.pts}
  - {file: neutral_right.png, expression: neutral}

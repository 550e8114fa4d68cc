keys:
  - frame: 0
    neutral: 1
  - frame: 12
    open: 0.8
    smile: 0.2

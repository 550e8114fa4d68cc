keys: [{frame: 0, smile: 0.0}, {frame: 30, smile: 1.0}, {frame: 40, smile: 0.5, open: 0.5}]

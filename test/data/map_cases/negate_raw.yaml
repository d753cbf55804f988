image: ../ten_by_ten.pgm
resolution: 0.1
origin: [-0.5, -0.5, 0.0]
negate: true
occupied_thresh: 0.65
free_thresh: 0.196
mode: raw

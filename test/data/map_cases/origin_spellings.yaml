image: ../ten_by_ten.pgm
resolution: 0.1
origin: [1e-1, -2E0, .5]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196

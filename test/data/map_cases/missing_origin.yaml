image: ../ten_by_ten.pgm
resolution: 0.1
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196

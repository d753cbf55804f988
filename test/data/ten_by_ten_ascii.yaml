# map_server file with comments, quoting and a mode
image: "ten_by_ten_ascii.pgm"
resolution: 0.1  # m/pixel
origin: [-0.5, -0.5, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary

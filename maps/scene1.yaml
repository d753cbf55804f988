image: scene1.pgm
resolution: 0.050000
origin: [-4.325000, -3.325000, 0.000000]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary


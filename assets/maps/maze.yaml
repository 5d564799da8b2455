# Made by make_maps.py: a 50 m x 50 m maze, 10 x 10 cells of 5 m.
image: maze.png
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary

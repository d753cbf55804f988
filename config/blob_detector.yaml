# blob_detector parameters (loaded by launch/arm.launch); defaults in alandr.nodes.blob_detector_node.
block_color: [0, 200, 0]    # RGB, the world file's block.color
hue_tolerance: 15
min_saturation: 100
min_value: 50
min_area_px: 20.0
plane_frame: base_link      # the block's top face is the plane z = plane_height of this frame (blob/point)
plane_height: 0.05          # m

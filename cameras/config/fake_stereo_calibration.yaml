%YAML:1.0
# The stereo calibration of cameras/config/fake_stereo.yaml: Aravis's simulated cameras have
# no optics, so this is a plausible made-up rig (320x240, f = 300 px, 0.1 m baseline along x)
# that lets their frames be recorded as a dataset. Minimal file: E, F and the rectification
# are computed when it is read (calibration_file.hpp).
image_width: 320
image_height: 240
M1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 300., 0., 160., 0., 300., 120., 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
M2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 300., 0., 160., 0., 300., 120., 0., 0., 1. ]
D2: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -0.1, 0., 0. ]
